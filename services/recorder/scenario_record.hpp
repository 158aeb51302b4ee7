// The scenario a recording ran, stored in the recording itself: one MCAP
// Metadata record named "toehold.scenario" that toehold-sim and
// toehold-recorder write and toehold-bag reads back, so a recording alone
// says which world it was made in (and `toehold-bag view` draws its stairs).
//
//   name         the scenario's `name`
//   source       the name or path the run was given (--scenario)
//   path         the file it was read from
//   yaml         that file's full text, as loaded
//   overrides    the --set assignments applied to it, one per line ("" for none)
//   urdf         the robot description's path
//   urdf_sha256  the SHA-256 of that file's bytes (lowercase hex)
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "toehold/mcap/mcap.hpp"
#include "toehold/model/model.hpp"
#include "toehold/services/scenario.hpp"

namespace toehold::services {

inline constexpr const char* kScenarioMetadataName = "toehold.scenario";

// The record's values for a run of `scenario`, read from its file (path:
// scenario.path) with `overrides` applied. Throws ScenarioError when the
// file or the URDF cannot be read, or an override holds a line break (the
// record keeps one per line).
std::map<std::string, std::string> ScenarioMetadata(const Scenario& scenario, const std::string& source,
                                                    const std::vector<std::string>& overrides,
                                                    const std::string& urdf_path);

// What a recording says about its scenario.
struct RecordedScenario {
  std::string name, source, path, yaml, urdf, urdf_sha256;
  std::vector<std::string> overrides;
};

// The recording's "toehold.scenario" record; nullopt when it has none.
// Throws ScenarioError when the record has no `yaml` or there are several.
std::optional<RecordedScenario> FindRecordedScenario(const mcap::Reader& reader);

// The recorded scenario text with its overrides, parsed by the services'
// loader (OverrideScenario, ParseScenario); errors name `recording`.
Scenario ParseRecordedScenario(const RecordedScenario& recorded, const model::Model& model,
                               const std::string& recording);

// SHA-256 (FIPS 180-4, OpenSSL) of `bytes`, lowercase hex.
std::string Sha256Hex(std::string_view bytes);

}  // namespace toehold::services
