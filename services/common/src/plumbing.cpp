#include "toehold/services/plumbing.hpp"

#include <spdlog/spdlog.h>

#include <dds/ddsi/ddsi_serdata.h>

#include <memory>

namespace toehold::services {

int RunPlumbingOnlyMain(int argc, char** argv, const PlumbingSpec& spec) {
  dds::InstallShutdownSignals();
  CLI::App app{spec.description + "\n\nNOTE: DDS plumbing only so far: subscribes to its inputs and publishes "
                                  "service_status; the algorithm and its outputs are not implemented yet."};
  CommonOptions options;
  AddCommonOptions(app, options);
  CLI11_PARSE(app, argc, argv);
  SetUpLogging(spec.service, options.log_level);
  return GuardedMain(spec.service, [&] {
    ServiceNode node(spec.service, options);
    std::vector<dds::Topic> topics;
    topics.reserve(spec.inputs.size() + spec.outputs.size());
    std::vector<std::unique_ptr<dds::RawReader>> readers;
    std::vector<std::unique_ptr<dds::RawWriter>> writers;
    std::vector<uint64_t> received(spec.inputs.size(), 0);
    for (const TopicInfo* in : spec.inputs) {
      topics.push_back(MakeTopic(node.participant(), *in, node.mode()));
      readers.push_back(std::make_unique<dds::RawReader>(node.participant(), topics.back()));
      node.Attach(*readers.back(), static_cast<dds_attach_t>(readers.size()));
    }
    for (const TopicInfo* out : spec.outputs) {
      topics.push_back(MakeTopic(node.participant(), *out, node.mode()));
      writers.push_back(std::make_unique<dds::RawWriter>(node.participant(), topics.back()));
    }
    node.SetState(toehold_msg_SERVICE_RUNNING, "plumbing only: no algorithm yet");
    node.Run([&](dds_attach_t token) {
      const size_t i = static_cast<size_t>(token - 1);
      // Take and drop as serialized data: this service does not interpret inputs yet.
      struct ddsi_serdata* batch[16];
      dds_sample_info_t infos[16];
      dds_return_t n;
      while ((n = dds::Check(dds_takecdr(readers[i]->handle(), batch, 16, infos, DDS_ANY_STATE), "dds_takecdr",
                             readers[i]->topic_name())) > 0) {
        for (dds_return_t k = 0; k < n; ++k) {
          if (infos[k].valid_data) ++received[i];
          ddsi_serdata_unref(batch[k]);
        }
      }
    });
    for (size_t i = 0; i < spec.inputs.size(); ++i) {
      spdlog::info("{}: received {} samples on {}", spec.service, received[i], spec.inputs[i]->name);
    }
    return 0;
  });
}

}  // namespace toehold::services
