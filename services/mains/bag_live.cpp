// toehold-bag view --live: the running stack in a browser. Serves the page on
// http://127.0.0.1:PORT/ and, on the same port, the Foxglove WebSocket
// protocol (subprotocol foxglove.websocket.v1, Boost.Beast): every topic of
// the wire contract as a cdr channel with its omgidl schema (the ones
// recordings store, so Foxglove Studio decodes them too), and toehold/view
// (json): the page's frames at the display rate, the bodies' poses by
// forward kinematics as in the replay.
//
// The DDS readers of the per-tick topics are best-effort, keep-last 1: a live
// view forwards the newest sample of each topic at every poll (every 10 ms)
// and never holds a lockstep stack back.
#include <dds/ddsi/ddsi_serdata.h>
#include <spdlog/spdlog.h>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "bag.hpp"
#include "toehold/dds/dds.hpp"
#include "toehold/services/idl_schema.hpp"
#include "toehold/services/topics.hpp"

namespace toehold::services::bag {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace fs = std::filesystem;
using tcp = asio::ip::tcp;
using nlohmann::json;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr const char* kViewTopic = "toehold/view";
constexpr size_t kMaxQueued = 2000;  // messages a slow client may have pending; newer ones are dropped

uint64_t NowNs() {
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

class Server;

// One connection: an HTTP request (the page), or a WebSocket client.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket socket, Server& server) : http_(std::move(socket)), server_(server) {}
  void Start() { ReadRequest(); }
  // A message on `channel` to this client if it subscribed to it.
  void Publish(uint32_t channel, uint64_t time_ns, std::string_view payload);
  void SendText(std::string text) { Queue(std::make_shared<std::string>(std::move(text)), false); }

 private:
  void ReadRequest();
  void Respond();
  void ReadMessage();
  void OnMessage(const std::string& text);
  void Queue(std::shared_ptr<const std::string> data, bool binary);
  void WriteNext();

  beast::tcp_stream http_;
  std::optional<websocket::stream<beast::tcp_stream>> ws_;
  beast::flat_buffer buffer_;
  http::request<http::string_body> request_;
  std::shared_ptr<http::response<http::string_body>> response_;
  std::deque<std::pair<std::shared_ptr<const std::string>, bool>> queue_;
  std::map<uint32_t, uint32_t> subscription_of_channel_;
  Server& server_;
};

class Server {
 public:
  Server(asio::io_context& io, int port, std::string page, json channels)
      : acceptor_(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<uint16_t>(port))),
        page_(std::move(page)),
        channels_(std::move(channels)) {
    Accept();
  }
  int port() const { return acceptor_.local_endpoint().port(); }
  const std::string& page() const { return page_; }
  void Joined(const std::shared_ptr<Session>& s) {
    sessions_.push_back(s);
    s->SendText(json{{"op", "serverInfo"},
                     {"name", "toehold-bag view --live"},
                     {"capabilities", json::array()},
                     {"supportedEncodings", json::array()},
                     {"metadata", json::object()},
                     {"sessionId", std::to_string(NowNs())}}
                    .dump());
    s->SendText(json{{"op", "advertise"}, {"channels", channels_}}.dump());
  }
  void Publish(uint32_t channel, uint64_t time_ns, std::string_view payload) {
    std::erase_if(sessions_, [](const std::weak_ptr<Session>& w) { return w.expired(); });
    for (const auto& w : sessions_)
      if (auto s = w.lock()) s->Publish(channel, time_ns, payload);
  }
  bool HasChannel(uint32_t id) const {
    for (const json& c : channels_)
      if (c["id"] == id) return true;
    return false;
  }

 private:
  void Accept() {
    acceptor_.async_accept([this](beast::error_code ec, tcp::socket socket) {
      if (!ec) std::make_shared<Session>(std::move(socket), *this)->Start();
      if (ec != asio::error::operation_aborted) Accept();
    });
  }
  tcp::acceptor acceptor_;
  std::string page_;
  json channels_;
  std::vector<std::weak_ptr<Session>> sessions_;
};

void Session::ReadRequest() {
  http::async_read(http_, buffer_, request_, [self = shared_from_this()](beast::error_code ec, size_t) {
    if (!ec) self->Respond();
  });
}

void Session::Respond() {
  if (websocket::is_upgrade(request_)) {
    ws_.emplace(std::move(http_));
    ws_->set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_->set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::sec_websocket_protocol, kSubprotocol); }));
    ws_->async_accept(request_, [self = shared_from_this()](beast::error_code ec) {
      if (ec) {
        spdlog::warn("view --live: WebSocket handshake failed: {}", ec.message());
        return;
      }
      self->server_.Joined(self);
      self->ReadMessage();
    });
    return;
  }
  const std::string_view target(request_.target().data(), request_.target().size());
  const bool page =
      request_.method() == http::verb::get && (target == "/" || target.starts_with("/?") || target == "/index.html");
  response_ = std::make_shared<http::response<http::string_body>>(page ? http::status::ok : http::status::not_found,
                                                                  request_.version());
  response_->set(http::field::content_type, page ? "text/html; charset=utf-8" : "text/plain");
  response_->body() = page ? server_.page() : "not found: the page is at /\n";
  response_->keep_alive(false);
  response_->prepare_payload();
  http::async_write(http_, *response_, [self = shared_from_this()](beast::error_code, size_t) {
    beast::error_code ignored;
    self->http_.socket().shutdown(tcp::socket::shutdown_send, ignored);
  });
}

void Session::ReadMessage() {
  buffer_.clear();
  ws_->async_read(buffer_, [self = shared_from_this()](beast::error_code ec, size_t) {
    if (ec) return;  // closed: the session ends with its last handler
    if (self->ws_->got_text()) self->OnMessage(beast::buffers_to_string(self->buffer_.data()));
    self->ReadMessage();
  });
}

// The client's subscribe / unsubscribe (other operations are not offered in serverInfo's capabilities).
void Session::OnMessage(const std::string& text) {
  const json m = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!m.is_object() || !m.contains("op")) return;
  if (m["op"] == "subscribe" && m.contains("subscriptions")) {
    for (const json& s : m["subscriptions"]) {
      if (!s.contains("id") || !s.contains("channelId")) continue;
      const auto channel = s["channelId"].get<uint32_t>();
      if (server_.HasChannel(channel)) subscription_of_channel_[channel] = s["id"].get<uint32_t>();
    }
    spdlog::info("view --live: a client subscribes to {} channels", subscription_of_channel_.size());
  } else if (m["op"] == "unsubscribe" && m.contains("subscriptionIds")) {
    for (const json& id : m["subscriptionIds"])
      std::erase_if(subscription_of_channel_, [&](const auto& kv) { return kv.second == id.get<uint32_t>(); });
  }
}

void Session::Publish(uint32_t channel, uint64_t time_ns, std::string_view payload) {
  const auto it = subscription_of_channel_.find(channel);
  if (it == subscription_of_channel_.end() || !ws_ || queue_.size() >= kMaxQueued) return;
  // Message Data: opcode 0x01, subscription id (u32), timestamp (u64 ns), payload; little-endian.
  auto data = std::make_shared<std::string>(1 + 4 + 8 + payload.size(), '\0');
  (*data)[0] = 0x01;
  const uint32_t sub = it->second;
  for (int i = 0; i < 4; ++i) (*data)[1 + i] = static_cast<char>((sub >> (8 * i)) & 0xff);
  for (int i = 0; i < 8; ++i) (*data)[5 + i] = static_cast<char>((time_ns >> (8 * i)) & 0xff);
  std::memcpy(data->data() + 13, payload.data(), payload.size());
  Queue(std::move(data), true);
}

void Session::Queue(std::shared_ptr<const std::string> data, bool binary) {
  queue_.emplace_back(std::move(data), binary);
  if (queue_.size() == 1) WriteNext();
}

void Session::WriteNext() {
  ws_->binary(queue_.front().second);
  ws_->async_write(asio::buffer(*queue_.front().first), [self = shared_from_this()](beast::error_code ec, size_t) {
    if (ec) {
      self->queue_.clear();
      return;
    }
    self->queue_.pop_front();
    if (!self->queue_.empty()) self->WriteNext();
  });
}

// The page's code with an empty replay: it fills itself from toehold/view.
std::string LivePage(const ReplayScene& scene, const ViewOptions& opt) {
  json topics = json::object();
  for (const TopicInfo& info : kAllTopics) topics[std::string(info.name)] = true;
  const json page = {{"live", true},           {"recording", "live"},    {"rate", opt.rate},       {"topics", topics},
                     {"world", scene.world()}, {"robot", scene.robot()}, {"frames", json::array()}};
  std::string path = (fs::temp_directory_path() / "toehold-live-XXXXXX").string();
  const int fd = mkstemp(path.data());
  if (fd < 0) throw std::runtime_error("view --live: cannot create a temporary file");
  close(fd);
  struct Remove {
    std::string path;
    ~Remove() { std::remove(path.c_str()); }
  } remove{path};
  BuildPage(page, opt.tools_dir, path);
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

int Live(const LiveOptions& opt) {
  if (!(opt.view.rate > 0)) throw std::invalid_argument("view: --rate must be > 0");
  CheckPageBuild(opt.view.tools_dir, fs::temp_directory_path() / "view.html");
  const model::Model model = model::Model::FromUrdfFile(opt.view.urdf);
  ReplayScene scene(model, opt.view.scenario, opt.view.scenario_overrides);
  if (opt.view.scenario.empty()) spdlog::warn("view --live: no --scenario: drawing flat ground");

  // Every topic of the wire contract: one channel each, then the page's.
  const dds::Participant participant(dds::ResolveDomainConfig(opt.domain, "recorder"));
  const TimeMode mode = opt.realtime ? TimeMode::kRealtime : TimeMode::kLockstep;
  struct Stream {
    const TopicInfo* info;
    std::unique_ptr<dds::Topic> topic;
    std::unique_ptr<dds::RawReader> reader;
    std::unique_ptr<SampleDecoder> decoder;
    uint32_t channel;
  };
  std::vector<Stream> streams;
  json channels = json::array();
  for (const TopicInfo& info : kAllTopics) {
    Stream s{&info, std::make_unique<dds::Topic>(MakeTopic(participant, info, mode)), nullptr,
             std::make_unique<SampleDecoder>(info.descriptor), static_cast<uint32_t>(streams.size() + 1)};
    const dds::Qos qos(info.kind == TopicKind::kStream ? dds::QosProfile::kRealtime : s.topic->profile());
    s.reader = std::make_unique<dds::RawReader>(participant, *s.topic, qos);
    const std::string type(info.type_name);
    channels.push_back({{"id", s.channel},
                        {"topic", info.name},
                        {"encoding", "cdr"},
                        {"schemaName", type},
                        {"schema", IdlSchema::Builtin().Flattened(type)},
                        {"schemaEncoding", "omgidl"}});
    streams.push_back(std::move(s));
  }
  const uint32_t view_channel = static_cast<uint32_t>(streams.size() + 1);
  channels.push_back({{"id", view_channel},
                      {"topic", kViewTopic},
                      {"encoding", "json"},
                      {"schemaName", "toehold.ViewFrame"},
                      {"schema", R"({"type":"object","description":"one frame of toehold-bag view's page"})"},
                      {"schemaEncoding", "jsonschema"}});

  asio::io_context io;
  std::unique_ptr<Server> listening;
  try {
    listening = std::make_unique<Server>(io, opt.port, LivePage(scene, opt.view), channels);
  } catch (const boost::system::system_error& e) {
    throw std::runtime_error("view --live: cannot listen on 127.0.0.1:" + std::to_string(opt.port) + ": " +
                             e.code().message());
  }
  Server& server = *listening;
  std::printf("http://127.0.0.1:%d/\n", server.port());
  std::fflush(stdout);
  spdlog::info(
      "view --live: the page at http://127.0.0.1:{}/, the Foxglove WebSocket protocol on ws://127.0.0.1:{}/ "
      "(DDS domain {})",
      server.port(), server.port(), participant.domain_id());

  // The newest sample of each topic the page draws.
  std::optional<toehold_msg_GroundTruth> truth;
  std::optional<toehold_msg_RobotState> state;
  std::optional<toehold_msg_EstimatorState> estimator;
  std::optional<toehold_msg_PlannerReference> reference;
  std::optional<toehold_msg_ControllerDiagnostics> diagnostics;
  std::optional<int64_t> t0;
  uint64_t last_frame_tick = UINT64_MAX;
  auto next_frame = std::chrono::steady_clock::now();
  const auto frame_period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / opt.view.rate));
  std::vector<char> bytes;
  std::string why;

  auto poll = [&] {
    ddsi_serdata* batch[64];
    dds_sample_info_t infos[64];
    for (Stream& s : streams) {
      const dds_return_t n = dds_takecdr(s.reader->handle(), batch, 64, infos, DDS_ANY_STATE);
      if (n < 0) {
        spdlog::warn("view --live: dds_takecdr on {}: {}", s.info->name, dds_strretcode(n));
        continue;
      }
      for (int k = 0; k < n; ++k) {
        if (infos[k].valid_data) {
          const uint32_t size = ddsi_serdata_size(batch[k]);
          bytes.resize(size);
          ddsi_serdata_to_ser(batch[k], 0, size, bytes.data());
          const std::string_view cdr(bytes.data(), size);
          server.Publish(s.channel, static_cast<uint64_t>(infos[k].source_timestamp), cdr);
          if (s.decoder->Decode(cdr, why)) {
            const void* p = s.decoder->sample();
            if (s.info->name == TopicOf<toehold_msg_GroundTruth>::kInfo.name)
              truth = *static_cast<const toehold_msg_GroundTruth*>(p);
            if (s.info->name == TopicOf<toehold_msg_RobotState>::kInfo.name)
              state = *static_cast<const toehold_msg_RobotState*>(p);
            if (s.info->name == TopicOf<toehold_msg_EstimatorState>::kInfo.name)
              estimator = *static_cast<const toehold_msg_EstimatorState*>(p);
            if (s.info->name == TopicOf<toehold_msg_PlannerReference>::kInfo.name)
              reference = *static_cast<const toehold_msg_PlannerReference*>(p);
            if (s.info->name == TopicOf<toehold_msg_ControllerDiagnostics>::kInfo.name)
              diagnostics = *static_cast<const toehold_msg_ControllerDiagnostics*>(p);
          }
        }
        ddsi_serdata_unref(batch[k]);
      }
    }
    // A frame when the display period is up and the base pose and the joint angles are of one tick.
    const auto now = std::chrono::steady_clock::now();
    if (now < next_frame || !state) return;
    const toehold_msg_Header* base = truth ? &truth->header : estimator ? &estimator->header : nullptr;
    if (!base || base->tick != state->header.tick || state->header.tick == last_frame_tick) return;
    if (state->joint_name_hash != model.joint_name_hash()) return;  // another robot: nothing to draw
    ReplayScene::Samples in;
    in.pelvis = truth ? &truth->pelvis : &estimator->pelvis;
    in.q = state->q;
    const uint64_t tick = state->header.tick;
    auto same_tick = [&](const auto& o) { return o && o->header.tick == tick ? &*o : nullptr; };
    in.truth = same_tick(truth);
    in.estimator = same_tick(estimator);
    in.reference = reference ? &*reference : nullptr;  // the planner's and the controller's lag a tick at most
    in.diagnostics = diagnostics ? &*diagnostics : nullptr;
    if (!t0) t0 = state->header.stamp_ns;
    const std::string frame = scene.Frame(static_cast<double>(state->header.stamp_ns - *t0) * 1e-9, tick, in).dump();
    server.Publish(view_channel, NowNs(), frame);
    last_frame_tick = tick;
    next_frame = now + frame_period;
  };

  asio::steady_timer timer(io);
  std::function<void()> arm = [&] {
    timer.expires_after(std::chrono::milliseconds(10));
    timer.async_wait([&](beast::error_code ec) {
      if (ec) return;
      poll();
      arm();
    });
  };
  arm();
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](beast::error_code, int) { io.stop(); });
  io.run();
  spdlog::info("view --live: stopped");
  return 0;
}

}  // namespace toehold::services::bag
