#include "runtime/motion/bvh.hpp"

#include "runtime/core/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

namespace hullcap {
namespace {

// Limits that keep hostile input from exhausting memory; far above any real file.
constexpr std::size_t kMaxJoints = 100000;
constexpr int kMaxChannelsPerJoint = 6;
constexpr long long kMaxFrames = 100000000;

struct Token {
  std::string_view text;
  int line = 0;
};

// Splits the text into whitespace-separated tokens, with '{' and '}' always
// tokens of their own, remembering each token's line.
class Lexer {
 public:
  Lexer(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  // Next token, or an empty token at the end of the text.
  Token next() {
    skip_space();
    Token t;
    t.line = line_;
    if (pos_ >= text_.size()) return t;
    const std::size_t begin = pos_;
    if (text_[pos_] == '{' || text_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < text_.size() && !is_space(text_[pos_]) && text_[pos_] != '{' &&
             text_[pos_] != '}')
        ++pos_;
    }
    t.text = text_.substr(begin, pos_ - begin);
    return t;
  }

  Token peek() {
    const std::size_t pos = pos_;
    const int line = line_;
    Token t = next();
    pos_ = pos;
    line_ = line;
    return t;
  }

  // The rest of the current line (without the line break), trimmed; used for
  // joint names, which may contain spaces.
  std::string_view rest_of_line() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r' && text_[pos_] != '{')
      ++pos_;
    std::string_view s = text_.substr(begin, pos_ - begin);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
  }

  // Moves to the start of the next line; returns false at the end of the text.
  // `out` is the line's content without its line break.
  bool read_line(std::string_view& out, int& line) {
    if (pos_ >= text_.size()) return false;
    line = line_;
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    out = text_.substr(begin, pos_ - begin);
    if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
    return true;
  }

  // Skips spaces and tabs, then one line break if present (after "Frame Time: t").
  void finish_line() {
    while (pos_ < text_.size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\r'))
      ++pos_;
    if (pos_ < text_.size() && text_[pos_] == '\n') {
      ++pos_;
      ++line_;
    }
  }

  int line() const { return line_; }

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw Error(fmt::format("{}:{}: {}", file_, line, what));
  }

 private:
  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
  }
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  std::string_view text_;
  const std::string& file_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

std::string shown(const Token& t) {
  if (t.text.empty()) return "end of file";
  std::string s(t.text.substr(0, 40));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return fmt::format("'{}'", s);
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           auto lower = [](char c) {
             return (c >= 'A' && c <= 'Z') ? static_cast<char>(c + 32) : c;
           };
           return lower(x) == lower(y);
         });
}

// Parses a finite decimal number (a leading '+' is allowed, as strtod does).
bool parse_double(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(out);
}

bool parse_int(std::string_view s, long long& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

bool channel_from_name(std::string_view s, Channel& c) {
  static constexpr std::array<std::string_view, 6> kNames = {"Xposition", "Yposition", "Zposition",
                                                             "Xrotation", "Yrotation", "Zrotation"};
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (iequals(s, kNames[i])) {
      c = static_cast<Channel>(i);
      return true;
    }
  }
  return false;
}

class Parser {
 public:
  Parser(std::string_view text, std::string name)
      : file_(std::move(name)), lex_(text, file_), text_size_(text.size()) {}

  BvhClip parse() {
    clip_.file = file_;
    Token t = lex_.next();
    if (!iequals(t.text, "HIERARCHY"))
      lex_.fail(t.line, fmt::format("expected HIERARCHY, found {}", shown(t)));
    t = lex_.next();
    if (!iequals(t.text, "ROOT"))
      lex_.fail(t.line, fmt::format("expected ROOT, found {}", shown(t)));
    while (iequals(t.text, "ROOT")) {
      parse_joint(t, -1);
      t = lex_.next();
    }
    if (!iequals(t.text, "MOTION"))
      lex_.fail(t.line,
                fmt::format("expected ROOT or MOTION after the hierarchy, found {}", shown(t)));
    parse_motion();
    return std::move(clip_);
  }

 private:
  Eigen::Vector3d parse_offset() {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      const Token t = lex_.next();
      if (!parse_double(t.text, v[i]))
        lex_.fail(t.line, fmt::format("OFFSET: expected a number, found {}", shown(t)));
    }
    return v;
  }

  // Parses one ROOT/JOINT block (keyword already read) and its children,
  // iteratively so that deep nesting cannot overflow the stack.
  void parse_joint(const Token& keyword, int parent) {
    struct Open {
      int joint;
      int line;
    };
    std::vector<Open> stack;
    open_joint(keyword, parent, stack);
    while (!stack.empty()) {
      const Token t = lex_.next();
      BvhJoint& j = clip_.joints[static_cast<std::size_t>(stack.back().joint)];
      if (iequals(t.text, "OFFSET")) {
        if (seen_offset_.back())
          lex_.fail(t.line, fmt::format("second OFFSET in joint '{}'", j.name));
        seen_offset_.back() = true;
        const Eigen::Vector3d v = parse_offset();
        clip_.joints[static_cast<std::size_t>(stack.back().joint)].offset = v;
      } else if (iequals(t.text, "CHANNELS")) {
        if (j.end_site) lex_.fail(t.line, "an End Site has no CHANNELS (expected OFFSET or '}')");
        if (seen_channels_.back())
          lex_.fail(t.line, fmt::format("second CHANNELS in joint '{}'", j.name));
        seen_channels_.back() = true;
        parse_channels(stack.back().joint);
      } else if (iequals(t.text, "JOINT") || iequals(t.text, "End")) {
        if (j.end_site) lex_.fail(t.line, "an End Site has no children (expected OFFSET or '}')");
        if (!seen_offset_.back())
          lex_.fail(t.line, fmt::format("joint '{}': expected OFFSET before its children", j.name));
        open_joint(t, stack.back().joint, stack);
      } else if (t.text == "}") {
        if (!seen_offset_.back())
          lex_.fail(t.line, fmt::format("joint '{}' has no OFFSET", j.name));
        stack.pop_back();
        seen_offset_.pop_back();
        seen_channels_.pop_back();
      } else if (iequals(t.text, "MOTION") || iequals(t.text, "ROOT")) {
        lex_.fail(t.line, fmt::format("unbalanced braces: {} inside joint '{}' (opened at line "
                                      "{}), expected '}}' first",
                                      t.text, j.name, stack.back().line));
      } else if (t.text.empty()) {
        lex_.fail(t.line, fmt::format("unexpected end of file: expected '}}' closing joint '{}' "
                                      "opened at line {}",
                                      j.name, stack.back().line));
      } else {
        lex_.fail(t.line, fmt::format("in joint '{}': expected OFFSET, CHANNELS, JOINT, End Site "
                                      "or '}}', found {}",
                                      j.name, shown(t)));
      }
    }
  }

  template <typename Stack>
  void open_joint(const Token& keyword, int parent, Stack& stack) {
    if (clip_.joints.size() >= kMaxJoints)
      lex_.fail(keyword.line, fmt::format("more than {} joints", kMaxJoints));
    BvhJoint j;
    j.parent = parent;
    j.line = keyword.line;
    if (iequals(keyword.text, "End")) {
      const Token site = lex_.next();
      if (!iequals(site.text, "Site"))
        lex_.fail(site.line, fmt::format("expected 'End Site', found 'End' {}", shown(site)));
      j.end_site = true;
      j.name = clip_.joints[static_cast<std::size_t>(parent)].name + " End Site";
    } else {
      const std::string_view name = lex_.rest_of_line();
      if (name.empty())
        lex_.fail(keyword.line, fmt::format("{}: expected a joint name", keyword.text));
      j.name = std::string(name);
    }
    const Token brace = lex_.next();
    if (brace.text != "{")
      lex_.fail(brace.line,
                fmt::format("joint '{}': expected '{{', found {}", j.name, shown(brace)));
    clip_.joints.push_back(std::move(j));
    stack.push_back({static_cast<int>(clip_.joints.size()) - 1, keyword.line});
    seen_offset_.push_back(false);
    seen_channels_.push_back(false);
  }

  void parse_channels(int joint) {
    const Token n_tok = lex_.next();
    long long n = 0;
    if (!parse_int(n_tok.text, n) || n < 0 || n > kMaxChannelsPerJoint)
      lex_.fail(n_tok.line, fmt::format("CHANNELS: expected a channel count from 0 to {}, found {}",
                                        kMaxChannelsPerJoint, shown(n_tok)));
    BvhJoint& j = clip_.joints[static_cast<std::size_t>(joint)];
    j.first_channel = clip_.channels;
    for (long long i = 0; i < n; ++i) {
      const Token c_tok = lex_.next();
      Channel c{};
      if (!channel_from_name(c_tok.text, c))
        lex_.fail(c_tok.line,
                  fmt::format("CHANNELS of '{}': declared {} channels but channel {} is {}, "
                              "expected Xposition, Yposition, Zposition, Xrotation, Yrotation "
                              "or Zrotation",
                              j.name, n, i + 1, shown(c_tok)));
      if (std::find(j.channels.begin(), j.channels.end(), c) != j.channels.end())
        lex_.fail(c_tok.line,
                  fmt::format("CHANNELS of '{}': {} appears twice", j.name, channel_name(c)));
      j.channels.push_back(c);
    }
    clip_.channels += static_cast<int>(n);
  }

  void parse_motion() {
    Token t = lex_.next();
    if (!iequals(t.text, "Frames:"))
      lex_.fail(t.line, fmt::format("expected 'Frames:' after MOTION, found {}", shown(t)));
    t = lex_.next();
    long long frames = 0;
    if (!parse_int(t.text, frames) || frames < 0)
      lex_.fail(t.line, fmt::format("Frames: expected a frame count, found {}", shown(t)));
    if (frames == 0) lex_.fail(t.line, "Frames: 0, expected at least one frame of motion");
    if (frames > kMaxFrames)
      lex_.fail(t.line, fmt::format("Frames: {} is more than the {} this reader accepts", frames,
                                    kMaxFrames));
    const int frames_line = t.line;
    t = lex_.next();
    const Token time_tok = lex_.next();
    if (!iequals(t.text, "Frame") || !iequals(time_tok.text, "Time:"))
      lex_.fail(t.line, fmt::format("expected 'Frame Time:', found {}", shown(t)));
    t = lex_.next();
    double frame_time = 0;
    if (!parse_double(t.text, frame_time) || frame_time <= 0)
      lex_.fail(t.line, fmt::format("Frame Time: expected a positive number of seconds, found {}",
                                    shown(t)));
    lex_.finish_line();
    clip_.frame_time = frame_time;

    const auto n_channels = static_cast<std::size_t>(clip_.channels);
    if (n_channels == 0) {
      // Rows of no values cannot be counted: there must simply be nothing left.
      std::string_view rest;
      int line = 0;
      while (lex_.read_line(rest, line))
        if (rest.find_first_not_of(" \t") != std::string_view::npos)
          lex_.fail(line, "the hierarchy declares no channels, expected no motion values");
      clip_.frames = static_cast<int>(frames);
      return;
    }
    // Each value takes at least two characters: reserve no more than the text
    // can hold, whatever the header claims.
    clip_.motion.reserve(
        std::min(static_cast<std::size_t>(frames) * n_channels, text_size_ / 2 + 1));
    long long rows = 0;
    std::string_view line_text;
    int line = 0;
    while (lex_.read_line(line_text, line)) {
      std::size_t pos = 0;
      std::size_t values = 0;
      bool any = false;
      while (true) {
        while (pos < line_text.size() && (line_text[pos] == ' ' || line_text[pos] == '\t')) ++pos;
        if (pos >= line_text.size()) break;
        std::size_t end = pos;
        while (end < line_text.size() && line_text[end] != ' ' && line_text[end] != '\t') ++end;
        const std::string_view word = line_text.substr(pos, end - pos);
        if (!any && rows >= frames)
          lex_.fail(line, fmt::format("more motion lines than the {} declared by 'Frames:' "
                                      "(line {})",
                                      frames, frames_line));
        any = true;
        double v = 0;
        if (!parse_double(word, v))
          lex_.fail(line, fmt::format("frame {}: value {} is {}, expected a number", rows + 1,
                                      values + 1, shown(Token{word, line})));
        if (values >= n_channels)
          lex_.fail(line, fmt::format("frame {}: more than the {} values the hierarchy declares",
                                      rows + 1, n_channels));
        clip_.motion.push_back(v);
        ++values;
        pos = end;
      }
      if (!any) continue;  // blank lines (and a final line break) are harmless
      if (values != n_channels)
        lex_.fail(line, fmt::format("frame {}: {} values, expected {} (the channels the hierarchy "
                                    "declares)",
                                    rows + 1, values, n_channels));
      ++rows;
    }
    if (rows < frames)
      lex_.fail(lex_.line(), fmt::format("truncated motion: {} frames, but 'Frames:' (line {}) "
                                         "declares {}",
                                         rows, frames_line, frames));
    clip_.frames = static_cast<int>(rows);
  }

  std::string file_;
  Lexer lex_;
  std::size_t text_size_;
  BvhClip clip_;
  std::vector<bool> seen_offset_;
  std::vector<bool> seen_channels_;
};

Eigen::Quaterniond axis_rotation(Channel c, double degrees) {
  const double a = degrees * (std::numbers::pi / 180.0);
  switch (c) {
    case Channel::kXrotation:
      return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()));
    case Channel::kYrotation:
      return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()));
    case Channel::kZrotation:
      return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()));
    default:
      return Eigen::Quaterniond::Identity();
  }
}

}  // namespace

std::string_view channel_name(Channel c) {
  static constexpr std::array<std::string_view, 6> kNames = {"Xposition", "Yposition", "Zposition",
                                                             "Xrotation", "Yrotation", "Zrotation"};
  return kNames[static_cast<std::size_t>(c)];
}

int BvhClip::find(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (!joints[i].end_site && joints[i].name == name) return static_cast<int>(i);
  return -1;
}

std::vector<int> BvhClip::children(int joint) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].parent == joint) out.push_back(static_cast<int>(i));
  return out;
}

BvhClip parse_bvh_text(std::string_view text, std::string name) {
  return Parser(text, std::move(name)).parse();
}

BvhClip parse_bvh(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open the BVH file", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(fmt::format("{}: read error", path.string()));
  return parse_bvh_text(ss.str(), path.string());
}

void bvh_rest_pose(const BvhClip& clip, BvhLocalPose& out) {
  out.rotation.assign(clip.joints.size(), Eigen::Quaterniond::Identity());
  out.translation.resize(clip.joints.size());
  for (std::size_t i = 0; i < clip.joints.size(); ++i) out.translation[i] = clip.joints[i].offset;
}

void bvh_local_pose(const BvhClip& clip, int frame, BvhLocalPose& out) {
  HULLCAP_CHECK(frame >= 0 && frame < clip.frames, "frame {} outside [0, {})", frame, clip.frames);
  const double* row = clip.row(frame);
  out.rotation.resize(clip.joints.size());
  out.translation.resize(clip.joints.size());
  for (std::size_t i = 0; i < clip.joints.size(); ++i) {
    const BvhJoint& j = clip.joints[i];
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Eigen::Vector3d t = j.offset;
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      const double v = row[static_cast<std::size_t>(j.first_channel) + c];
      const Channel ch = j.channels[c];
      if (ch <= Channel::kZposition) {
        t[static_cast<int>(ch)] = v;
      } else {
        q = q * axis_rotation(ch, v);
      }
    }
    out.rotation[i] = q.normalized();
    out.translation[i] = t;
  }
}

void bvh_forward_kinematics(const BvhClip& clip, const BvhLocalPose& local, BvhGlobalPose& out) {
  const std::size_t n = clip.joints.size();
  HULLCAP_CHECK(local.rotation.size() == n && local.translation.size() == n,
                "local pose has {} rotations / {} translations for {} joints",
                local.rotation.size(), local.translation.size(), n);
  out.position.resize(n);
  out.rotation.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix3d r = local.rotation[i].toRotationMatrix();
    const int p = clip.joints[i].parent;
    if (p < 0) {
      out.position[i] = local.translation[i];
      out.rotation[i] = r;
    } else {
      const auto pi = static_cast<std::size_t>(p);
      out.position[i] = out.position[pi] + out.rotation[pi] * local.translation[i];
      out.rotation[i] = out.rotation[pi] * r;
    }
  }
}

BvhGlobalPose bvh_forward_kinematics(const BvhClip& clip, int frame) {
  BvhLocalPose local;
  bvh_local_pose(clip, frame, local);
  BvhGlobalPose global;
  bvh_forward_kinematics(clip, local, global);
  return global;
}

}  // namespace hullcap
