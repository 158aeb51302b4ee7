// What toehold-bag's subcommands share: decoding recorded samples into this
// build's C types, and the `view` subcommand's page (bag_view.cpp: the
// replay of a recording; bag_live.cpp: the live view of a running stack).
#pragma once

#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "toehold.h"
#include "toehold/model/model.hpp"
#include "toehold/services/scenario.hpp"

namespace toehold::services::bag {

// Decodes a recorded sample into the generated C type, after checking it.
class SampleDecoder {
 public:
  explicit SampleDecoder(const dds_topic_descriptor_t* desc) : desc_(desc), sample_(desc->m_size + 16) {}
  // false (with `why`) when the bytes do not form a valid sample of the type.
  bool Decode(std::string_view cdr, std::string& why) {
    if (cdr.size() < 4 || cdr[0] != 0 || cdr[1] != 1) {
      why = "not little-endian plain CDR";
      return false;
    }
    scratch_.assign(cdr.begin() + 4, cdr.end());
    uint32_t off = 0;
    if (!dds_stream_normalize_data(scratch_.data(), &off, static_cast<uint32_t>(scratch_.size()), false, kXcdr1,
                                   desc_->m_ops)) {
      why = "the bytes are not a valid " + std::string(desc_->m_typename);
      return false;
    }
    std::memset(sample_.data(), 0, sample_.size());
    dds_istream_t is;
    dds_istream_init(&is, static_cast<uint32_t>(scratch_.size()), scratch_.data(), kXcdr1);
    dds_stream_read(&is, sample_.data(), desc_->m_ops);
    dds_istream_fini(&is);
    return true;
  }
  const void* sample() const { return sample_.data(); }

 private:
  static constexpr uint32_t kXcdr1 = 1;  // CDR_ENC_VERSION_1: the @final types are plain XCDR1
  const dds_topic_descriptor_t* desc_;
  std::vector<char> sample_;
  std::vector<char> scratch_;
};

struct ViewOptions {
  std::string recording;
  std::string output;    // default: view.html next to the recording
  std::string scenario;  // name or path: the stairs; empty: the recording's own (its toehold.scenario record)
  std::vector<std::string> scenario_overrides;  // key.path=value, as toehold-sim --set, on top of the scenario used
  std::string urdf;                             // the robot
  std::string tools_dir;                        // deploy/tools (node, esbuild, three.js)
  double rate = 60;                             // display frames per second of recording
};

// What the page draws: the world (ground, the scenario's stairs), the robot's
// shapes, and per frame every drawn body's pose by forward kinematics of the
// joint angles on the base pose, with the markers, contact forces, walking
// state and step count.
class ReplayScene {
 public:
  // `scenario` (name or path) empty: flat ground. Throws on a bad scenario.
  ReplayScene(const model::Model& model, const std::string& scenario, const std::vector<std::string>& overrides);
  // A scenario already loaded (none: flat ground); `label` names it on the
  // page (world.scenario), `source` says where it came from (world.scenario_source).
  ReplayScene(const model::Model& model, const std::optional<Scenario>& scenario, const std::string& label,
              const std::string& source);
  const nlohmann::json& world() const { return world_; }
  const nlohmann::json& robot() const { return robot_; }
  struct Samples {
    const toehold_msg_Pose* pelvis = nullptr;  // required
    const double* q = nullptr;                 // required: the joint angles, wire order
    const toehold_msg_GroundTruth* truth = nullptr;
    const toehold_msg_EstimatorState* estimator = nullptr;
    const toehold_msg_PlannerReference* reference = nullptr;
    const toehold_msg_ControllerDiagnostics* diagnostics = nullptr;
  };
  nlohmann::json Frame(double t, uint64_t tick, const Samples& s);

 private:
  const model::Model& model_;
  model::Data data_;
  Eigen::VectorXd q_;
  std::vector<int> drawn_;  // bodies with a shape, in body order
  nlohmann::json world_, robot_;
};

// Throws unless deploy/tools can build the page (build.mjs, three.js,
// esbuild) and `output`'s directory exists.
void CheckPageBuild(const std::string& tools_dir, const std::string& output);
// The page: `page` (JSON) bundled with the viewer and three.js into `output`.
void BuildPage(const nlohmann::json& page, const std::string& tools_dir, const std::string& output);

// Writes a self-contained HTML replay of the recording (three.js, no
// network); returns the process exit code. Throws on bad input.
int View(const ViewOptions& options);

struct LiveOptions {
  ViewOptions view;
  int port = 8765;  // on 127.0.0.1: the page (HTTP) and the Foxglove WebSocket protocol
  std::optional<long> domain;
  bool realtime = false;  // the stack's QoS profile for the per-tick topics
};

// Serves the page and streams the running stack's topics (Foxglove
// WebSocket protocol, plus the page's frames on toehold/view) until SIGINT
// or SIGTERM.
int Live(const LiveOptions& options);

}  // namespace toehold::services::bag
