#include "monitor_command.h"

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include <dds/dds.h>

#include "framegraph.h"
#include "framegraph/transport/entity.h"
#include "framegraph/transport/take.h"
#include "framegraph/transport/topics.h"
#include "framegraph/transport/wire_mapping.h"

namespace framegraph::cli {
namespace {

// Per child frame: what arrived, and how late.
struct FrameStats {
  std::string parent;
  std::string authority;
  bool is_static = false;
  std::uint64_t messages = 0;
  std::chrono::steady_clock::time_point first_rx{};
  std::chrono::steady_clock::time_point last_rx{};
  double delay_sum_s = 0;
  double delay_max_s = 0;
};

void Drain(dds_entity_t reader, bool is_static, std::map<std::string, FrameStats>& stats) {
  transport::TakeEach<framegraph_wire_TransformBatch, 64>(reader, [&](const framegraph_wire_TransformBatch& batch) {
    const core::TimePoint now = Now();
    const auto rx = std::chrono::steady_clock::now();
    for (std::uint32_t k = 0; k < batch.transforms._length; ++k) {
      const framegraph_wire_StampedTransform& t = batch.transforms._buffer[k];
      FrameStats& s = stats[t.child_frame != nullptr ? t.child_frame : ""];
      s.parent = t.parent_frame != nullptr ? t.parent_frame : "";
      s.authority = batch.authority != nullptr ? batch.authority : "";
      s.is_static = is_static;
      if (s.messages == 0) s.first_rx = rx;
      s.last_rx = rx;
      ++s.messages;
      // A static transform's stamp is when it was set, so its "delay" is its age: not shown.
      if (!is_static) {
        const double delay_s = core::ToSeconds(now - transport::FromWire(t.stamp));
        s.delay_sum_s += delay_s;
        s.delay_max_s = s.messages == 1 ? delay_s : std::max(s.delay_max_s, delay_s);
      }
    }
  });
}

void Print(const std::map<std::string, FrameStats>& stats, double elapsed_s) {
  std::printf("\nframegraph monitor: %.1f s, %zu frames (subscribed to %s and %s)\n", elapsed_s, stats.size(),
              transport::kTfTopic, transport::kTfStaticTopic);
  std::printf("%-24s %-20s %10s %10s %12s %12s  %s\n", "FRAME", "PARENT", "MESSAGES", "RATE [Hz]", "DELAY AVG [s]",
              "DELAY MAX [s]", "AUTHORITY");
  for (const auto& [child, s] : stats) {
    std::string rate = "static";
    std::string avg = "-";
    std::string max = "-";
    if (!s.is_static) {
      const double span_s = std::chrono::duration<double>(s.last_rx - s.first_rx).count();
      rate = s.messages > 1 && span_s > 0 ? Fixed(static_cast<double>(s.messages - 1) / span_s, 2) : "-";
      avg = Fixed(s.delay_sum_s / static_cast<double>(s.messages), 6);
      max = Fixed(s.delay_max_s, 6);
    }
    std::printf("%-24s %-20s %10llu %10s %13s %13s  %s\n", child.c_str(), s.parent.c_str(),
                static_cast<unsigned long long>(s.messages), rate.c_str(), avg.c_str(), max.c_str(),
                s.authority.c_str());
  }
  std::fflush(stdout);
}

}  // namespace

CLI::App* MonitorCommand::Register(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "monitor",
      "Per-frame message rate and delay (receive time minus stamp, average and maximum), like tf2_monitor, "
      "refreshed every --interval.");
  app->add_option("--duration", duration_s_, "Stop after S seconds (0 = until Ctrl-C)")->check(CLI::NonNegativeNumber);
  app->add_option("--interval", interval_s_, "Seconds between reports")->capture_default_str()->check(
      CLI::Range(0.05, 3600.0));
  app->add_flag("--once", once_, "Print only the final report (with --duration)");
  flags_.Add(app, "Unused by monitor (it needs no server)");
  app->footer(
      "monitor subscribes to framegraph/tf and framegraph/tf_static itself: delay is measured on arrival, which\n"
      "only a subscriber sees, every message is counted, and it works without a running framegraphd.\n"
      "Rates are over the whole run; static frames show 'static' and no delay.");
  return app;
}

int MonitorCommand::Run() {
  if (once_ && duration_s_ <= 0) {
    std::cerr << "framegraph monitor: --once needs --duration\n";
    return 2;
  }
  InstallStopHandler();
  std::unique_ptr<Client> client = MakeClient(flags_, "monitor");
  if (client == nullptr) return 1;
  try {
    const dds_entity_t participant = client->participant();
    transport::Entity tf_topic =
        transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, transport::kTfTopic);
    transport::Entity static_topic =
        transport::CreateTopic(participant, &framegraph_wire_TransformBatch_desc, transport::kTfStaticTopic);
    transport::Qos tf_qos = transport::TfReaderQos();
    transport::Qos static_qos = transport::TfStaticReaderQos();
    transport::Entity tf_reader(dds_create_reader(participant, tf_topic.get(), tf_qos.get(), nullptr),
                                "dds_create_reader(framegraph/tf)");
    transport::Entity static_reader(dds_create_reader(participant, static_topic.get(), static_qos.get(), nullptr),
                                    "dds_create_reader(framegraph/tf_static)");
    transport::Entity waitset(dds_create_waitset(participant), "dds_create_waitset");
    transport::Entity tf_cond(dds_create_readcondition(tf_reader.get(), DDS_ANY_STATE), "dds_create_readcondition");
    transport::Entity static_cond(dds_create_readcondition(static_reader.get(), DDS_ANY_STATE),
                                  "dds_create_readcondition");
    transport::CheckDds(dds_waitset_attach(waitset.get(), tf_cond.get(), 0), "dds_waitset_attach");
    transport::CheckDds(dds_waitset_attach(waitset.get(), static_cond.get(), 1), "dds_waitset_attach");

    std::map<std::string, FrameStats> stats;
    const auto start = std::chrono::steady_clock::now();
    const auto end = duration_s_ > 0 ? start + std::chrono::nanoseconds(static_cast<std::int64_t>(duration_s_ * 1e9))
                                     : std::chrono::steady_clock::time_point::max();
    const auto interval = std::chrono::nanoseconds(static_cast<std::int64_t>(interval_s_ * 1e9));
    auto next_report = start + interval;
    while (!StopRequested()) {
      const auto now = std::chrono::steady_clock::now();
      if (now >= end) break;
      // Short waits so Ctrl-C and the report clock are honoured promptly.
      dds_waitset_wait(waitset.get(), nullptr, 0, DDS_MSECS(50));
      Drain(tf_reader.get(), false, stats);
      Drain(static_reader.get(), true, stats);
      if (!once_ && std::chrono::steady_clock::now() >= next_report) {
        Print(stats, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        next_report += interval;
      }
    }
    Print(stats, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  } catch (const std::exception& e) {
    std::cerr << "framegraph monitor: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace framegraph::cli
