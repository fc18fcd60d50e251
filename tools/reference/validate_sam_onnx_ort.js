// Runs an ONNX model with ONNX Runtime's Node binding loaded straight from an unpacked onnxruntime-node
// package (no install script, no onnxruntime-common: a minimal Tensor class stands in for it).
//   node validate_sam_onnx_ort.js JOB.json
// JOB: {"binding": path to onnxruntime_binding.node, "model": path, "threads": 1,
//       "runs": [{"inputs": {name: {"file": raw little-endian data, "type": "float32", "dims": [...]}},
//                 "outputs": [names], "out_prefix": path prefix}]}
// Writes OUT_PREFIX + name + ".bin" (raw float32) and OUT_PREFIX + name + ".json" ({"dims": [...]}).
'use strict';
const fs = require('fs');

class Tensor {
  constructor(type, data, dims) {
    this.type = type;
    this.data = data;
    this.dims = dims;
    this.location = 'cpu';
  }
}

const job = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
let binding;
try {
  binding = require(job.binding);
} catch (e) {
  console.error(`ort: cannot load the ONNX Runtime Node binding ${job.binding}: ${e.message}`);
  process.exit(3);
}
binding.initOrtOnce(3, Tensor, true);
const session = new binding.InferenceSession();
session.loadModel(job.model, {intraOpNumThreads: job.threads || 1, executionProviders: ['cpu']});

for (const run of job.runs) {
  const feeds = {};
  for (const [name, spec] of Object.entries(run.inputs)) {
    const buf = fs.readFileSync(spec.file);
    const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
    feeds[name] = new Tensor(spec.type, spec.type === 'float32' ? new Float32Array(ab) : new BigInt64Array(ab), spec.dims);
  }
  const fetches = {};
  for (const name of run.outputs) fetches[name] = null;
  const t0 = process.hrtime.bigint();
  const out = session.run(feeds, fetches, {});
  const ms = Number(process.hrtime.bigint() - t0) / 1e6;
  for (const name of run.outputs) {
    const t = out[name];
    fs.writeFileSync(run.out_prefix + name + '.bin', Buffer.from(t.data.buffer, t.data.byteOffset, t.data.byteLength));
    fs.writeFileSync(run.out_prefix + name + '.json', JSON.stringify({dims: t.dims, ms: ms}));
  }
}
