#include "runtime/geometry/camera.hpp"

#include "runtime/core/error.hpp"

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace hullcap {

Eigen::Vector2d Camera::distort(const Eigen::Vector2d& n) const {
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4];
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d Camera::undistort(const Eigen::Vector2d& d) const {
  Eigen::Vector2d n = d;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d err = distort(n) - d;
    n -= err;
    if (err.squaredNorm() < 1e-24) break;
  }
  return n;
}

bool Camera::has_distortion() const {
  for (double v : dist) {
    if (v != 0.0) return true;
  }
  return false;
}

std::optional<Eigen::Vector2d> Camera::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d c = to_camera(world);
  if (c.z() <= 1e-9) return std::nullopt;
  const Eigen::Vector2d d = distort({c.x() / c.z(), c.y() / c.z()});
  return Eigen::Vector2d{K(0, 0) * d.x() + K(0, 1) * d.y() + K(0, 2), K(1, 1) * d.y() + K(1, 2)};
}

Eigen::Vector3d Camera::ray(const Eigen::Vector2d& pixel) const {
  const double y = (pixel.y() - K(1, 2)) / K(1, 1);
  const double x = (pixel.x() - K(0, 2) - K(0, 1) * y) / K(0, 0);
  const Eigen::Vector2d n = undistort({x, y});
  return (R.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0)).normalized();
}

namespace {

// An !!opencv-matrix node declares its rows and cols before its data; OpenCV
// allocates rows x cols before reading it, so a hostile size must be refused
// first (a 16-element bound covers every matrix of a rig).
void check_matrix_size(const cv::FileNode& node, const std::string& field,
                       const std::string& where) {
  if (!node.isMap()) return;
  const cv::FileNode rows = node["rows"], cols = node["cols"];
  if (rows.empty() || cols.empty()) return;
  const double r = rows.real(), c = cols.real();
  if (!(r >= 0 && c >= 0 && r * c <= 16)) {
    throw Error(fmt::format("{}: field '{}' declares a {}x{} matrix; expected at most 16 elements",
                            where, field, r, c));
  }
}

template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> read_matrix(const cv::FileNode& node, const std::string& field,
                                              const std::string& where) {
  cv::Mat m;
  if (node[field].empty()) throw Error(fmt::format("{}: missing field '{}'", where, field));
  check_matrix_size(node[field], field, where);
  try {
    node[field] >> m;
  } catch (const cv::Exception& e) {
    throw Error(fmt::format("{}: field '{}' is not a matrix: {}", where, field, e.what()));
  }
  if (m.total() != static_cast<std::size_t>(Rows * Cols)) {
    throw Error(fmt::format("{}: field '{}' must have {}x{} elements, has {}", where, field, Rows,
                            Cols, m.total()));
  }
  m = m.reshape(1, Rows);
  m.convertTo(m, CV_64F);
  Eigen::Matrix<double, Rows, Cols> out;
  cv::cv2eigen(m, out);
  if (!out.allFinite())
    throw Error(fmt::format("{}: field '{}' has non-finite values", where, field));
  return out;
}

}  // namespace

namespace {

Rig parse_rig_nodes(const cv::FileStorage& fs, const std::string& where_file) {
  const cv::FileNode cams = fs["cameras"];
  if (cams.empty() || !cams.isSeq()) {
    throw Error(fmt::format("{}: expected a sequence 'cameras'", where_file));
  }
  Rig rig;
  int i = 0;
  for (const auto& node : cams) {
    const std::string where = fmt::format("{}: cameras[{}]", where_file, i);
    if (!node.isMap()) throw Error(fmt::format("{}: expected a mapping", where));
    Camera cam;
    cam.name =
        node["name"].empty() ? fmt::format("cam{}", i) : static_cast<std::string>(node["name"]);
    if (node["width"].empty() || node["height"].empty() || !node["width"].isInt() ||
        !node["height"].isInt()) {
      throw Error(fmt::format("{}: missing or non-integer 'width' or 'height'", where));
    }
    cam.width = static_cast<int>(node["width"]);
    cam.height = static_cast<int>(node["height"]);
    if (cam.width <= 0 || cam.height <= 0 || cam.width > 16384 || cam.height > 16384) {
      throw Error(fmt::format("{}: image size {}x{} out of range", where, cam.width, cam.height));
    }
    cam.K = read_matrix<3, 3>(node, "K", where);
    if (cam.K(0, 0) <= 0 || cam.K(1, 1) <= 0) {
      throw Error(fmt::format("{}: K must have positive focal lengths", where));
    }
    if (!node["dist"].empty()) {
      cv::Mat d;
      check_matrix_size(node["dist"], "dist", where);
      node["dist"] >> d;
      if (d.total() != 5 && d.total() != 4) {
        throw Error(
            fmt::format("{}: 'dist' must have 4 or 5 coefficients (k1 k2 p1 p2 [k3])", where));
      }
      d = d.reshape(1, 1);
      d.convertTo(d, CV_64F);
      for (int k = 0; k < static_cast<int>(d.total()); ++k) {
        const double v = d.at<double>(k);
        if (!std::isfinite(v)) {
          throw Error(fmt::format("{}: field 'dist' has non-finite values", where));
        }
        cam.dist[static_cast<std::size_t>(k)] = v;
      }
    }
    cam.R = read_matrix<3, 3>(node, "R", where);
    if (!(cam.R * cam.R.transpose()).isIdentity(1e-6) || cam.R.determinant() < 0) {
      throw Error(fmt::format("{}: 'R' is not a rotation matrix", where));
    }
    cam.t = read_matrix<3, 1>(node, "t", where);
    rig.cameras.push_back(std::move(cam));
    ++i;
  }
  if (rig.cameras.empty()) throw Error(fmt::format("{}: 'cameras' is empty", where_file));
  return rig;
}

}  // namespace

Rig parse_rig(const std::string& text, const std::string& where) {
  // OpenCV reports malformed YAML/XML/JSON, and nodes of the wrong kind met
  // while walking the tree, as cv::Exception (and, for some malformed input,
  // as a standard exception): each becomes an Error naming the file.
  try {
    cv::FileStorage fs;
    if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY)) {
      throw Error(fmt::format("{}: not a valid OpenCV FileStorage file", where));
    }
    return parse_rig_nodes(fs, where);
  } catch (const Error&) {
    throw;
  } catch (const cv::Exception& e) {
    throw Error(fmt::format("{}: not a valid OpenCV FileStorage rig: {}", where, e.what()));
  } catch (const std::exception& e) {  // OpenCV's parser lets std::length_error and others out
    throw Error(fmt::format("{}: not a valid OpenCV FileStorage rig: {}", where, e.what()));
  }
}

Rig read_rig(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open rig file", file.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return parse_rig(text.str(), file.string());
}

void write_rig(const Rig& rig, const std::filesystem::path& file) {
  cv::FileStorage fs(file.string(), cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw Error(fmt::format("{}: cannot write rig file", file.string()));
  fs << "cameras"
     << "[";
  for (const Camera& cam : rig.cameras) {
    cv::Mat K, R, t;
    cv::eigen2cv(cam.K, K);
    cv::eigen2cv(cam.R, R);
    cv::eigen2cv(cam.t, t);
    cv::Mat d(1, 5, CV_64F);
    for (int k = 0; k < 5; ++k) d.at<double>(k) = cam.dist[static_cast<std::size_t>(k)];
    fs << "{"
       << "name" << cam.name << "width" << cam.width << "height" << cam.height << "K" << K << "dist"
       << d << "R" << R << "t" << t << "}";
  }
  fs << "]";
}

Camera look_at_camera(const Eigen::Vector3d& position, const Eigen::Vector3d& target, int width,
                      int height, double focal_px) {
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.K << focal_px, 0, (width - 1) / 2.0, 0, focal_px, (height - 1) / 2.0, 0, 0, 1;
  const Eigen::Vector3d z = (target - position).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  cam.R.row(0) = x.transpose();
  cam.R.row(1) = y.transpose();
  cam.R.row(2) = z.transpose();
  cam.t = -cam.R * position;
  return cam;
}

}  // namespace hullcap
