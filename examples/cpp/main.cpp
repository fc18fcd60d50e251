// Runs a recording through an ESAM-VK session and prints the scene's instances.
//   esam_example RECORDING [--weights FILE] [--masks DIR] [--max-frames N]
#include <cstdio>
#include <cstdlib>
#include <string>

#include <esam/esam_vk.h>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s RECORDING [--weights FILE] [--masks DIR] [--max-frames N]\n", argv[0]);
    return 2;
  }
  esam::SessionConfig config;
  esam::RecordingOptions recording_options;
  for (int a = 2; a + 1 < argc; a += 2) {
    const std::string flag = argv[a], value = argv[a + 1];
    if (flag == "--weights")
      config.weights = value;
    else if (flag == "--masks")
      recording_options.masks = value;
    else if (flag == "--max-frames")
      recording_options.max_frames = std::strtoul(value.c_str(), nullptr, 10);
    else {
      std::fprintf(stderr, "unknown option %s\n", flag.c_str());
      return 2;
    }
  }
  try {
    esam::Recording recording(argv[1], recording_options);
    esam::Session session(config);
    std::printf("esam_vk %s, %s, segmenter: %s\n", esam::library_version(), recording.path().c_str(),
                session.segmenter().c_str());
    for (size_t i = 0; i < recording.size(); ++i) {
      const esam::FrameReport r = session.push(recording, i);
      std::printf("frame %s: %s%zu instances stored\n", r.name.c_str(), r.skipped ? "skipped, " : "", r.instances);
    }
    const esam::SceneMap map = session.scene();
    const auto instances = session.instances();
    std::printf("%zu instances over %zu map points\n", instances.size(), map.size());
    for (const esam::Instance& inst : instances)
      std::printf("  id %3u  score %.3f  %6zu points  box [%.2f %.2f %.2f]..[%.2f %.2f %.2f]\n", inst.id, inst.score,
                  inst.points.size(), inst.box[0], inst.box[1], inst.box[2], inst.box[3], inst.box[4], inst.box[5]);
  } catch (const esam::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
