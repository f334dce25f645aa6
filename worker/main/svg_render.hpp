#pragma once
// A side view (x-z plane) of an env's bodies at several moments, as an SVG picture: on top, every frame at its
// true place over the ground with older frames fainter, x ticks in metres; below, a strip of one panel per
// frame. Pure text output; thread-safe.
#include <string>
#include <vector>

#include "sprout/envs/env.hpp"

namespace sprout::worker {

// The bodies at one moment.
struct Frame {
  int step = 0;                     // control steps played (0 = the reset state)
  std::vector<envs::Shape> shapes;  // world coordinates
};

struct Picture {
  std::string title;     // first line, e.g. "half_cheetah: 200 steps, return 0.4884"
  std::string subtitle;  // second line, e.g. what the frames are
  std::vector<Frame> frames;
};

// The SVG document. Frames without shapes are drawn as empty panels. No throw beyond std::bad_alloc.
std::string render_svg(const Picture& picture);

}  // namespace sprout::worker
