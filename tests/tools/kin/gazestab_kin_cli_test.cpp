// gazestab-kin end to end: runs the binary on a few poses and compares its JSON with the library.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "kinematics/kin_test_support.hpp"

namespace gazestab::kin::test {
namespace {

/// A JSON value restricted to what gazestab-kin prints: numbers and nested arrays of numbers.
struct Value {
  double number = 0.0;
  std::vector<Value> items;
  bool is_array = false;
};

/// Minimal strict parser for {"key": value, ...}; sets ok = false on any syntax error.
class Parser {
 public:
  explicit Parser(const std::string& text) : s_(text) {}

  std::map<std::string, Value> object(bool& ok) {
    std::map<std::string, Value> out;
    ok = expect('{');
    while (ok) {
      std::string key;
      ok = string(key) && expect(':');
      if (!ok) break;
      Value v;
      ok = value(v);
      if (!ok) break;
      ok = out.emplace(key, v).second;  // no duplicate keys
      skip();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      ok = ok && expect('}');
      break;
    }
    skip();
    ok = ok && i_ == s_.size();
    return out;
  }

 private:
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_])) != 0) ++i_;
  }
  bool expect(char c) {
    skip();
    if (peek() != c) return false;
    ++i_;
    return true;
  }
  bool string(std::string& out) {
    if (!expect('"')) return false;
    const auto end = s_.find('"', i_);
    if (end == std::string::npos) return false;
    out = s_.substr(i_, end - i_);
    i_ = end + 1;
    return true;
  }
  bool value(Value& v) {
    skip();
    if (peek() == '[') {
      ++i_;
      v.is_array = true;
      while (true) {
        Value item;
        if (!value(item)) return false;
        v.items.push_back(item);
        skip();
        if (peek() == ',') {
          ++i_;
          continue;
        }
        return expect(']');
      }
    }
    const char* begin = s_.c_str() + i_;
    char* end = nullptr;
    v.number = std::strtod(begin, &end);
    if (end == begin) return false;
    i_ += static_cast<std::size_t>(end - begin);
    return true;
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

CliResult run_cli(const std::string& args) {
  const std::string base = std::string(GAZESTAB_BINARY_DIR) + "/gazestab_kin_cli_test." +
                           std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const std::string cmd = std::string("\"") + GAZESTAB_KIN_EXE + "\" " + args + " >\"" + base +
                          ".out\" 2>\"" + base + ".err\"";
  CliResult r;
  const int status = std::system(cmd.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(base + ".out");
  r.err = slurp(base + ".err");
  std::remove((base + ".out").c_str());
  std::remove((base + ".err").c_str());
  return r;
}

template <typename Derived>
void expect_equal(const Value& v, const Eigen::MatrixBase<Derived>& m, const char* key) {
  SCOPED_TRACE(key);
  ASSERT_TRUE(v.is_array);
  if (m.cols() == 1) {
    ASSERT_EQ(v.items.size(), static_cast<std::size_t>(m.rows()));
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      EXPECT_FALSE(v.items[static_cast<std::size_t>(i)].is_array);
      // 17 significant digits round-trip a double exactly.
      EXPECT_EQ(v.items[static_cast<std::size_t>(i)].number, m(i, 0)) << "index " << i;
    }
    return;
  }
  ASSERT_EQ(v.items.size(), static_cast<std::size_t>(m.rows()));
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    const Value& row = v.items[static_cast<std::size_t>(r)];
    ASSERT_TRUE(row.is_array);
    ASSERT_EQ(row.items.size(), static_cast<std::size_t>(m.cols()));
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      EXPECT_EQ(row.items[static_cast<std::size_t>(c)].number, m(r, c)) << r << "," << c;
    }
  }
}

TEST(GazestabKinCli, JsonMatchesLibrary) {
  const struct {
    const char* robot;
    std::array<double, 9> q_deg;
  } poses[] = {
      {"icub-v2", {0, 0, 0, 0, 0, 0, 0, 0, 10}},
      {"icub-v2", {-10, 5, -3, -5, 0, -20, -10, -5, 10}},
      {"icub-v1", {20, -15, 40, 15, -10, 30, 10, 20, 3.5}},
      {"icub-v1", {-45.5, 25, -20, -35, 18, -45, -25, -28, 45}},
  };
  for (const auto& p : poses) {
    const auto& a = p.q_deg;
    const std::string args =
        "--robot " + robot_path(p.robot) + " --torso " + std::to_string(a[0]) + " " +
        std::to_string(a[1]) + " " + std::to_string(a[2]) + " --head " + std::to_string(a[3]) +
        " " + std::to_string(a[4]) + " " + std::to_string(a[5]) + " " + std::to_string(a[6]) +
        " " + std::to_string(a[7]) + " " + std::to_string(a[8]);
    SCOPED_TRACE(args);
    const CliResult r = run_cli(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(r.err.empty()) << r.err;

    bool ok = false;
    Parser parser(r.out);
    const auto json = parser.object(ok);
    ASSERT_TRUE(ok) << r.out;
    EXPECT_EQ(json.size(), 7u);
    for (const char* key : {"x_fp", "J_E", "J_TN", "x_imu", "R_imu", "o_left", "o_right"}) {
      ASSERT_EQ(json.count(key), 1u) << key;
    }

    HeadKinematicsData d;
    ASSERT_EQ(compute(robot(p.robot), q_deg(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8]), d),
              KinStatus::ok);
    expect_equal(json.at("x_fp"), d.x_fp, "x_fp");
    expect_equal(json.at("J_E"), d.J_E, "J_E");
    expect_equal(json.at("J_TN"), d.J_TN, "J_TN");
    expect_equal(json.at("x_imu"), d.x_imu, "x_imu");
    expect_equal(json.at("R_imu"), d.R_root_imu, "R_imu");
    expect_equal(json.at("o_left"), d.o_left, "o_left");
    expect_equal(json.at("o_right"), d.o_right, "o_right");
  }
}

TEST(GazestabKinCli, SingularPoseFails) {
  const CliResult r = run_cli("--robot " + robot_path("icub-v2") + " --torso 0 0 0 --head 0 0 0 0 0 0");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("parallel"), std::string::npos) << r.err;
}

TEST(GazestabKinCli, BadArgumentsFail) {
  EXPECT_NE(run_cli("--robot " + robot_path("icub-v2") + " --head 0 0 0 0 0").exit_code, 0);
  EXPECT_NE(run_cli("--head 0 0 0 0 0 10").exit_code, 0);
  EXPECT_NE(run_cli("--robot /nonexistent.toml --head 0 0 0 0 0 10").exit_code, 0);
}

}  // namespace
}  // namespace gazestab::kin::test
