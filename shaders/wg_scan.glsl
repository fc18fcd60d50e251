// Workgroup-wide exclusive sum of one uint per invocation, in gl_LocalInvocationID.x order.
// One barrier, then each invocation adds up the values of the invocations before it: on lavapipe a
// barrier costs far more than a few shared loads, so this beats a log-step scan for the
// small workgroups the scan kernels use. No assumption about subgroup size or layout. Every
// invocation of the workgroup must call it, once per shader.
// Include it after `layout(local_size_x_id = 0) in;` (before it, glslang folds gl_WorkGroupSize to 1).
#ifndef ESAM_WG_SCAN_GLSL
#define ESAM_WG_SCAN_GLSL

shared uint wg_scan_buf[gl_WorkGroupSize.x];

// The sum of v over the invocations with a smaller local id (the last invocation adds its own v to
// get the workgroup's total).
uint wg_exclusive_sum(uint v) {
  const uint lid = gl_LocalInvocationID.x;
  wg_scan_buf[lid] = v;
  barrier();
  uint before = 0u;
  for (uint i = 0u; i < lid; ++i) before += wg_scan_buf[i];
  return before;
}

#endif
