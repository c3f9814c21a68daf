// The Middlebury multi-view data sets (Seitz et al., CVPR 2006): the
// "<name>_par.txt" camera file (P = K [R | t] per image) read into a Rig, and
// silhouettes by thresholding the black background.
#pragma once

#include "runtime/geometry/camera.hpp"

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace hullcap {

struct MiddleburyView {
  std::string image;  // file name, relative to the _par.txt folder
  Camera camera;
};

// Reads "<n>\n" then n lines "name k11 .. k33 r11 .. r33 t1 t2 t3". Images are
// width x height pixels (640 x 480 for the sparse rings); no lens distortion.
// Throws hullcap::Error naming the file, line and field on malformed input.
std::vector<MiddleburyView> read_middlebury_par(const std::filesystem::path& file, int width = 640,
                                                int height = 480);
Rig to_rig(const std::vector<MiddleburyView>& views);

struct SilhouetteOptions {
  double threshold = 0.19;  // max(B, G, R) / 255 above this is object (fraction of full scale)
  int dilate_px = 10;       // closing: dilation radius, pixels (Middlebury's recipe)
  int erode_px = 7;         // closing: erosion radius, pixels
};

// CV_8UC1 mask (255 = object) of a photograph on a black background: the
// Middlebury recipe (threshold, dilate, erode), which closes dark gaps in the
// object and keeps a few pixels of margin.
cv::Mat black_background_silhouette(const cv::Mat& bgr, const SilhouetteOptions& options = {});

}  // namespace hullcap
