// Deployment packaging as an operator meets it: a staged install (cmake --install into a
// temporary prefix) whose systemd units systemd-analyze accepts, and the Debian package's
// contents and maintainer scripts.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Output {
  int code = -1;
  std::string text;
};

Output run(const std::string& cmd) {
  Output o;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return o;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) o.text.append(buf, n);
  const int status = ::pclose(p);
  o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::vector<std::string> kUnits = {"apace-roudi.service", "apace-vio.service", "apace-planner.service",
                                         "apace-setpoint.service", "apace.target"};

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("apace_packaging_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Packaging, StagedInstallHasUnitsThatSystemdAccepts) {
  const fs::path prefix = scratch("stage") / "opt" / "apace";
  const Output install = run(std::string(APACE_CMAKE_COMMAND) + " --install " + APACE_BINARY_DIR + " --prefix " + prefix.string());
  ASSERT_EQ(install.code, 0) << install.text;
  for (const char* f : {"bin/apace-vio", "bin/apace-planner", "bin/apace-setpoint", "bin/apace-plan",
                        "share/apace/config/rt-deploy.yaml", "share/apace/config/roudi.toml",
                        "share/apace/config/cyclonedds-deploy-udp.xml", "share/apace/scenarios/paper_room.yaml",
                        "share/apace/plot_plan.py"}) {
    EXPECT_TRUE(fs::exists(prefix / f)) << f;
  }
  std::string units;
  for (const std::string& u : kUnits) {
    const fs::path unit = prefix / "lib/systemd/system" / u;
    ASSERT_TRUE(fs::exists(unit)) << u;
    units += " " + unit.string();
    const std::string text = read(unit);
    EXPECT_EQ(text.find("@APACE_PREFIX@"), std::string::npos) << u << " was not configured";
    if (u != "apace.target" && u != "apace-roudi.service") {
      EXPECT_NE(text.find("ExecStart=" + prefix.string() + "/bin/"), std::string::npos) << u;
      EXPECT_NE(text.find("LimitRTPRIO="), std::string::npos) << u;
      EXPECT_NE(text.find("LimitMEMLOCK=infinity"), std::string::npos) << u;
      EXPECT_NE(text.find("CPUAffinity="), std::string::npos) << u;
    }
  }
  // The installed process runs from the installed config (its relative paths resolve there).
  const Output planner = run("cd " + scratch("run").string() + " && timeout -s KILL 60 " + APACE_TEST_LAUNCHER + prefix.string() +
                             "/bin/apace-planner --config " + prefix.string() + "/share/apace/config/rt-deploy.yaml --duration 1");
  if (std::string(APACE_TEST_LAUNCHER).empty()) {
    EXPECT_EQ(planner.code, 0) << planner.text;
    EXPECT_NE(planner.text.find("share/apace/scenarios/paper_room.yaml"), std::string::npos) << planner.text;
  } else {
    // Under qemu-user, Cyclone's interface discovery for the deployment config (no interface
    // named: it enumerates them over netlink) fails with dds_create_domain: Error (-1), while
    // the tests' own configs name `lo` and run. The installed binary must still start and
    // resolve its installed configs, which its error names.
    std::cout << "emulated: installed apace-planner exit " << planner.code << ": " << planner.text << "\n";
    EXPECT_NE(planner.text.find("share/apace/config/cyclonedds-deploy-udp.xml"), std::string::npos) << planner.text;
  }
  const Output verify = run("systemd-analyze verify" + units);
  EXPECT_EQ(verify.code, 0) << verify.text;
  for (const std::string& u : kUnits) EXPECT_EQ(verify.text.find(u), std::string::npos) << verify.text;
}

TEST(Packaging, DebianPackageShipsBinariesUnitsAndMaintainerScripts) {
  const fs::path out = scratch("deb");
  const Output pack = run("cd " + std::string(APACE_BINARY_DIR) + " && " + APACE_CPACK_COMMAND + " -G DEB -B " + out.string());
  ASSERT_EQ(pack.code, 0) << pack.text;
  fs::path deb;
  for (const auto& e : fs::directory_iterator(out)) {
    if (e.path().extension() == ".deb") deb = e.path();
  }
  ASSERT_FALSE(deb.empty()) << pack.text;
  const Output contents = run("dpkg-deb -c " + deb.string());
  ASSERT_EQ(contents.code, 0) << contents.text;
  for (const char* f : {"./opt/apace/bin/apace-planner", "./opt/apace/bin/apace-setpoint", "./opt/apace/bin/apace-vio",
                        "./opt/apace/lib/systemd/system/apace-planner.service", "./opt/apace/share/apace/config/rt.yaml"}) {
    EXPECT_NE(contents.text.find(f), std::string::npos) << f;
  }
  const Output info = run("dpkg-deb -I " + deb.string());
  EXPECT_NE(info.text.find("Package: apace"), std::string::npos) << info.text;
  EXPECT_NE(info.text.find("postinst"), std::string::npos) << info.text;
  EXPECT_NE(info.text.find("prerm"), std::string::npos) << info.text;
  EXPECT_NE(info.text.find("Depends:"), std::string::npos) << info.text;
  // The units inside the package name the package's prefix.
  const Output unit = run("dpkg-deb --fsys-tarfile " + deb.string() + " | tar -xO ./opt/apace/lib/systemd/system/apace-planner.service");
  EXPECT_NE(unit.text.find("ExecStart=/opt/apace/bin/apace-planner"), std::string::npos) << unit.text;
  fs::remove_all(out);
}

}  // namespace
