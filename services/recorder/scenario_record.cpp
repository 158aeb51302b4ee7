#include "scenario_record.hpp"

#include <openssl/evp.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace toehold::services {

namespace {

std::string ReadBytes(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path + ": cannot read the " + what + " to record it");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ScenarioError(path + ": reading the " + what + " failed");
  return ss.str();
}

std::string Get(const std::map<std::string, std::string>& m, const std::string& key) {
  const auto it = m.find(key);
  return it == m.end() ? std::string() : it->second;
}

}  // namespace

// OpenSSL's digest (libcrypto), not one of our own.
std::string Sha256Hex(std::string_view bytes) {
  std::array<unsigned char, 32> digest{};
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest.data(), &length, EVP_sha256(), nullptr) != 1 ||
      length != digest.size()) {
    throw std::runtime_error("SHA-256: OpenSSL's EVP_Digest failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * digest.size());
  for (unsigned char b : digest) {
    hex += kHex[b >> 4];
    hex += kHex[b & 15];
  }
  return hex;
}

std::map<std::string, std::string> ScenarioMetadata(const Scenario& scenario, const std::string& source,
                                                    const std::vector<std::string>& overrides,
                                                    const std::string& urdf_path) {
  std::string lines;
  for (const std::string& o : overrides) {
    if (o.find_first_of("\r\n") != std::string::npos) {
      throw ScenarioError("override '" + o + "': expected one line (the recording keeps one override per line)");
    }
    lines += o + "\n";
  }
  return {{"name", scenario.name},
          {"source", source},
          {"path", scenario.path},
          {"yaml", ReadBytes(scenario.path, "scenario file")},
          {"overrides", lines},
          {"urdf", urdf_path},
          {"urdf_sha256", Sha256Hex(ReadBytes(urdf_path, "robot description"))}};
}

std::optional<RecordedScenario> FindRecordedScenario(const mcap::Reader& reader) {
  const mcap::Metadata* found = nullptr;
  int count = 0;
  for (const mcap::Metadata& m : reader.metadata()) {
    if (m.name != kScenarioMetadataName) continue;
    if (!found) found = &m;
    ++count;
  }
  if (!found) return std::nullopt;
  if (count > 1) {
    throw ScenarioError(reader.path() + ": expected one '" + kScenarioMetadataName + "' metadata record, found " +
                        std::to_string(count));
  }
  if (!found->values.contains("yaml")) {
    std::string keys;
    for (const auto& [k, v] : found->values) keys += (keys.empty() ? "" : ", ") + k;
    throw ScenarioError(reader.path() + ": the '" + kScenarioMetadataName +
                        "' metadata record has no 'yaml' (the scenario's text); its keys: " +
                        (keys.empty() ? std::string("none") : keys));
  }
  RecordedScenario r;
  r.name = Get(found->values, "name");
  r.source = Get(found->values, "source");
  r.path = Get(found->values, "path");
  r.yaml = Get(found->values, "yaml");
  r.urdf = Get(found->values, "urdf");
  r.urdf_sha256 = Get(found->values, "urdf_sha256");
  std::stringstream lines(Get(found->values, "overrides"));
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty()) r.overrides.push_back(line);
  }
  return r;
}

Scenario ParseRecordedScenario(const RecordedScenario& recorded, const model::Model& model,
                               const std::string& recording) {
  std::string source = recording + " (its " + kScenarioMetadataName + " record, scenario '" + recorded.name + "')";
  const std::string text =
      recorded.overrides.empty() ? recorded.yaml : OverrideScenario(recorded.yaml, recorded.overrides, source);
  if (!recorded.overrides.empty()) {
    source += " with";
    for (const std::string& a : recorded.overrides) source += " " + a;
  }
  Scenario s = ParseScenario(text, source, model);
  s.path = recorded.path;
  return s;
}

}  // namespace toehold::services
