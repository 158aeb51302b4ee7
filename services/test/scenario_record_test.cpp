// The scenario a recording carries (its "toehold.scenario" metadata record):
// what toehold-sim and toehold-recorder write is read back and parsed into
// the scenario the run loaded, overrides and all; malformed records are
// refused saying what was expected.
#include "../recorder/scenario_record.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <sstream>

namespace toehold::services {
namespace {

const model::Model& Robot() {
  static const model::Model m = model::Model::FromUrdfFile(TOEHOLD_URDF_PATH);
  return m;
}

std::string Tmp(const std::string& stem) { return "/tmp/toehold-screc-" + std::to_string(getpid()) + "-" + stem; }

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A recording holding these metadata records (and no messages).
std::string Write(const std::vector<mcap::Metadata>& records) {
  const std::string path = Tmp("rec.mcap");
  mcap::Writer w;
  w.Open(path);
  for (const mcap::Metadata& m : records) w.AddMetadata(m.name, m.values);
  w.Close();
  return path;
}

TEST(ScenarioRecord, Sha256MatchesTheFips180TestVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // Two blocks of padding.
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(ScenarioRecord, RoundTripsTheScenarioAsLoadedWithItsOverrides) {
  const std::vector<std::string> overrides = {"world.stairs.width=1.2", "walking.swing_time=0.5"};
  const Scenario loaded = LoadScenario(ScenarioPath("stairs_paper"), Robot(), overrides);
  const auto values = ScenarioMetadata(loaded, "stairs_paper", overrides, TOEHOLD_URDF_PATH);
  EXPECT_EQ(values.at("name"), "stairs_paper");
  EXPECT_EQ(values.at("source"), "stairs_paper");
  EXPECT_EQ(values.at("path"), ScenarioPath("stairs_paper"));
  EXPECT_EQ(values.at("yaml"), Slurp(ScenarioPath("stairs_paper"))) << "the file's full text";
  EXPECT_EQ(values.at("overrides"), "world.stairs.width=1.2\nwalking.swing_time=0.5\n");
  EXPECT_EQ(values.at("urdf_sha256"), Sha256Hex(Slurp(TOEHOLD_URDF_PATH)));
  const std::string path = Write({{"other", {{"k", "v"}}}, {kScenarioMetadataName, values}});
  const mcap::Reader r(path);
  const std::optional<RecordedScenario> rec = FindRecordedScenario(r);
  ASSERT_TRUE(rec.has_value());
  EXPECT_EQ(rec->name, "stairs_paper");
  EXPECT_EQ(rec->overrides, overrides);
  EXPECT_EQ(rec->urdf, TOEHOLD_URDF_PATH);
  const Scenario back = ParseRecordedScenario(*rec, Robot(), path);
  EXPECT_EQ(back.name, loaded.name);
  EXPECT_EQ(back.path, loaded.path);
  EXPECT_EQ(back.plant.stairs, true);
  EXPECT_EQ(back.plant.stairs_config.width, 1.2);
  EXPECT_EQ(back.plant.stairs_config.rise, loaded.plant.stairs_config.rise);
  EXPECT_EQ(back.plant.stairs_config.count, loaded.plant.stairs_config.count);
  EXPECT_EQ(back.walking.swing_time, 0.5);
  EXPECT_EQ(back.duration, loaded.duration);
  std::remove(path.c_str());
}

TEST(ScenarioRecord, ARecordingWithoutTheRecordHasNone) {
  const std::string path = Write({{"other", {{"k", "v"}}}});
  EXPECT_FALSE(FindRecordedScenario(mcap::Reader(path)).has_value());
  std::remove(path.c_str());
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(ScenarioRecord, MalformedRecordsAreRefusedSayingWhatWasExpected) {
  // No scenario text.
  std::string path = Write({{kScenarioMetadataName, {{"name", "x"}, {"path", "x.yaml"}}}});
  std::string e = ErrorOf([&] { FindRecordedScenario(mcap::Reader(path)); });
  EXPECT_NE(e.find("the 'toehold.scenario' metadata record has no 'yaml' (the scenario's text); its keys: name, path"),
            std::string::npos)
      << e;
  // Two of them.
  path = Write({{kScenarioMetadataName, {{"yaml", "a"}}}, {kScenarioMetadataName, {{"yaml", "b"}}}});
  e = ErrorOf([&] { FindRecordedScenario(mcap::Reader(path)); });
  EXPECT_NE(e.find("expected one 'toehold.scenario' metadata record, found 2"), std::string::npos) << e;
  // Text the loader refuses: the error names the recording and the key.
  path = Write({{kScenarioMetadataName, {{"name", "t"}, {"yaml", "name: t\nduration: 1\nworld: {ground: hills}\n"}}}});
  e = ErrorOf([&] { ParseRecordedScenario(*FindRecordedScenario(mcap::Reader(path)), Robot(), path); });
  EXPECT_NE(e.find(path + " (its toehold.scenario record, scenario 't')"), std::string::npos) << e;
  EXPECT_NE(e.find("world.ground"), std::string::npos) << e;
  // An override the loader refuses.
  path = Write(
      {{kScenarioMetadataName,
        {{"name", "t"}, {"yaml", "name: t\nduration: 1\nworld: {ground: flat}\n"}, {"overrides", "duration\n"}}}});
  e = ErrorOf([&] { ParseRecordedScenario(*FindRecordedScenario(mcap::Reader(path)), Robot(), path); });
  EXPECT_NE(e.find("override 'duration': expected key.path=value"), std::string::npos) << e;
  std::remove(path.c_str());
  // Writing: an override over two lines, an unreadable scenario file.
  Scenario sc = LoadScenario(ScenarioPath("stand"), Robot());
  e = ErrorOf([&] { ScenarioMetadata(sc, "stand", {"duration=1\nname=x"}, TOEHOLD_URDF_PATH); });
  EXPECT_NE(e.find("expected one line"), std::string::npos) << e;
  sc.path = "/nonexistent/stand.yaml";
  e = ErrorOf([&] { ScenarioMetadata(sc, "stand", {}, TOEHOLD_URDF_PATH); });
  EXPECT_NE(e.find("/nonexistent/stand.yaml: cannot read the scenario file"), std::string::npos) << e;
}

}  // namespace
}  // namespace toehold::services
