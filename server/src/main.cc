// framegraphd: parses flags, loads the configuration, wires the server, waits for SIGINT/SIGTERM.
// All logic lives in framegraph::server_lib.
#include <cctype>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "framegraph/server/config.h"
#include "framegraph/server/http_server.h"
#include "framegraph/server/server.h"
#include "framegraph/transport/entity.h"

namespace {

spdlog::level::level_enum ToSpdlog(framegraph::config::LogLevel level) {
  using framegraph::config::LogLevel;
  switch (level) {
    case LogLevel::TRACE: return spdlog::level::trace;
    case LogLevel::DEBUG: return spdlog::level::debug;
    case LogLevel::WARN: return spdlog::level::warn;
    case LogLevel::ERROR: return spdlog::level::err;
    case LogLevel::OFF: return spdlog::level::off;
    default: return spdlog::level::info;
  }
}

// ---- the start-up line about DDS Security ---------------------------------------------------
// framegraphd says whether the Cyclone configuration it runs with turns DDS Security on and, if
// so, whose identity it authenticates as: the subject of the configured identity certificate
// (docs/security.md). The configuration is the one transport::ResolveConfig picks: the
// --cyclone-config / config-file setting, else CYCLONEDDS_URI, else the embedded loopback default
// (no security). Cyclone itself verifies the certificate, the governance and the permissions when
// the participant is created; this only reads the certificate's subject and validity, so a
// minimal DER reader suffices and no OpenSSL is linked.

// Reads a whole file; nullopt if it cannot.
std::optional<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Cyclone expands ${VAR} and ${VAR:-default} in its configuration; so does this (other forms are
// left as they are: they only matter if they appear in the identity certificate's path).
std::string ExpandEnv(std::string_view text) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t open = text.find("${", i);
    if (open == std::string_view::npos) break;
    const std::size_t close = text.find('}', open);
    if (close == std::string_view::npos) break;
    out.append(text.substr(i, open - i));
    const std::string_view body = text.substr(open + 2, close - open - 2);
    const std::size_t dash = body.find(":-");
    const std::string name(body.substr(0, dash));
    const char* value = std::getenv(name.c_str());
    if (value != nullptr && *value != '\0') {
      out.append(value);
    } else if (dash != std::string_view::npos) {
      out.append(body.substr(dash + 2));
    }
    i = close + 1;
  }
  out.append(text.substr(i));
  return out;
}

// The Cyclone XML text of `source`: raw XML, or a comma-separated list of file:// URIs and paths
// (what CYCLONEDDS_URI and --cyclone-config accept).
std::string CycloneConfigText(const std::string& source) {
  if (source.empty() || source.front() == '<') return source;
  std::string text;
  std::stringstream items(source);
  std::string item;
  while (std::getline(items, item, ',')) {
    const std::size_t first = item.find_first_not_of(" \t\n");
    if (first == std::string::npos) continue;
    item = item.substr(first, item.find_last_not_of(" \t\n") - first + 1);
    if (item.front() == '<') {
      text += item;
      continue;
    }
    if (item.rfind("file://", 0) == 0) item.erase(0, 7);
    text += ReadFile(ExpandEnv(item)).value_or("");
  }
  return text;
}

// The text of the first <tag>…</tag> in `xml` (Cyclone's element names are case-insensitive).
std::optional<std::string> ElementText(const std::string& xml, const std::string& tag) {
  std::string lower(xml);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::string name(tag);
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::size_t open = lower.find("<" + name);
  while (open != std::string::npos) {
    const char next = open + 1 + name.size() < lower.size() ? lower[open + 1 + name.size()] : '\0';
    if (next == '>' || next == ' ' || next == '\t' || next == '\n' || next == '/') break;
    open = lower.find("<" + name, open + 1);  // e.g. <SecurityX>: not ours
  }
  if (open == std::string::npos) return std::nullopt;
  const std::size_t start = lower.find('>', open);
  if (start == std::string::npos || lower[start - 1] == '/') return std::string();
  const std::size_t end = lower.find("</" + name, start);
  if (end == std::string::npos) return std::nullopt;
  return xml.substr(start + 1, end - start - 1);
}

std::vector<std::uint8_t> Base64Decode(std::string_view text) {
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (const char c : text) {
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+') v = 62;
    else if (c == '/') v = 63;
    if (v < 0) continue;  // whitespace, padding
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xffu));
    }
  }
  return out;
}

// One DER element: its tag and the bounds of its contents within the buffer.
struct Der {
  std::uint8_t tag = 0;
  std::size_t begin = 0, end = 0;  // contents
  std::size_t next = 0;            // the element after this one
};

// The DER element at `at` (within `limit`); nullopt if malformed (multi-byte tags are not needed).
std::optional<Der> ReadDer(const std::vector<std::uint8_t>& b, std::size_t at, std::size_t limit) {
  if (at + 2 > limit) return std::nullopt;
  Der d;
  d.tag = b[at];
  std::size_t length = b[at + 1];
  std::size_t header = 2;
  if (length & 0x80u) {
    const std::size_t n = length & 0x7fu;
    if (n == 0 || n > 3 || at + 2 + n > limit) return std::nullopt;
    length = 0;
    for (std::size_t k = 0; k < n; ++k) length = (length << 8) | b[at + 2 + k];
    header += n;
  }
  d.begin = at + header;
  d.end = d.begin + length;
  if (d.end > limit) return std::nullopt;
  d.next = d.end;
  return d;
}

// RFC 2253 names of the attribute types a certificate subject usually has (OID bytes after 55 04).
std::string AttributeName(const std::vector<std::uint8_t>& b, const Der& oid) {
  const std::size_t n = oid.end - oid.begin;
  if (n == 3 && b[oid.begin] == 0x55 && b[oid.begin + 1] == 0x04) {
    switch (b[oid.begin + 2]) {
      case 3: return "CN";
      case 6: return "C";
      case 7: return "L";
      case 8: return "ST";
      case 9: return "STREET";
      case 10: return "O";
      case 11: return "OU";
      default: break;
    }
  }
  // Anything else as a dotted OID (RFC 2253 §2.3).
  std::string dotted;
  std::uint64_t value = 0;
  for (std::size_t k = oid.begin; k < oid.end; ++k) {
    value = (value << 7) | (b[k] & 0x7fu);
    if (b[k] & 0x80u) continue;
    if (dotted.empty()) {
      const std::uint64_t first = value < 80 ? value / 40 : 2;
      dotted = std::to_string(first) + "." + std::to_string(value - 40 * first);
    } else {
      dotted += "." + std::to_string(value);
    }
    value = 0;
  }
  return dotted;
}

// RFC 2253 form of a DER Name (last RDN first, as `openssl x509 -nameopt RFC2253` prints it).
std::optional<std::string> NameText(const std::vector<std::uint8_t>& b, const Der& name) {
  std::vector<std::string> rdns;
  for (std::size_t at = name.begin; at < name.end;) {
    const auto set = ReadDer(b, at, name.end);
    if (!set || set->tag != 0x31) return std::nullopt;
    std::string rdn;
    for (std::size_t a = set->begin; a < set->end;) {
      const auto pair = ReadDer(b, a, set->end);
      if (!pair || pair->tag != 0x30) return std::nullopt;
      const auto oid = ReadDer(b, pair->begin, pair->end);
      if (!oid || oid->tag != 0x06) return std::nullopt;
      const auto value = ReadDer(b, oid->next, pair->end);
      if (!value) return std::nullopt;
      std::string escaped;
      for (std::size_t k = value->begin; k < value->end; ++k) {
        const char c = static_cast<char>(b[k]);
        const bool edge = (k == value->begin && (c == ' ' || c == '#')) || (k + 1 == value->end && c == ' ');
        if (edge || std::string_view(",+\"\\<>;").find(c) != std::string_view::npos) escaped += '\\';
        escaped += c;
      }
      if (!rdn.empty()) rdn += '+';
      rdn += AttributeName(b, *oid) + "=" + escaped;
      a = pair->next;
    }
    rdns.push_back(rdn);
    at = set->next;
  }
  std::string text;
  for (auto it = rdns.rbegin(); it != rdns.rend(); ++it) text += (text.empty() ? "" : ",") + *it;
  return text;
}

// An X.509 UTCTime or GeneralizedTime as seconds since the epoch; nullopt if malformed.
std::optional<std::time_t> DerTime(const std::vector<std::uint8_t>& b, const Der& t) {
  std::string s(b.begin() + static_cast<std::ptrdiff_t>(t.begin), b.begin() + static_cast<std::ptrdiff_t>(t.end));
  if (t.tag == 0x17 && s.size() == 13) s = (s[0] < '5' ? "20" : "19") + s;  // YYMMDDHHMMSSZ
  if (s.size() != 15 || s.back() != 'Z') return std::nullopt;
  std::tm tm{};
  try {
    tm.tm_year = std::stoi(s.substr(0, 4)) - 1900;
    tm.tm_mon = std::stoi(s.substr(4, 2)) - 1;
    tm.tm_mday = std::stoi(s.substr(6, 2));
    tm.tm_hour = std::stoi(s.substr(8, 2));
    tm.tm_min = std::stoi(s.substr(10, 2));
    tm.tm_sec = std::stoi(s.substr(12, 2));
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return timegm(&tm);
}

struct CertificateInfo {
  std::string subject;  // RFC 2253
  std::time_t not_after = 0;
};

// Subject and end of validity of the first certificate in a PEM text.
std::optional<CertificateInfo> ReadCertificate(const std::string& pem) {
  constexpr std::string_view kBegin = "-----BEGIN CERTIFICATE-----";
  const std::size_t begin = pem.find(kBegin);
  const std::size_t end = pem.find("-----END CERTIFICATE-----");
  if (begin == std::string::npos || end == std::string::npos || end < begin) return std::nullopt;
  const std::vector<std::uint8_t> der =
      Base64Decode(std::string_view(pem).substr(begin + kBegin.size(), end - begin - kBegin.size()));
  const auto cert = ReadDer(der, 0, der.size());
  if (!cert || cert->tag != 0x30) return std::nullopt;
  const auto tbs = ReadDer(der, cert->begin, cert->end);
  if (!tbs || tbs->tag != 0x30) return std::nullopt;
  // tbsCertificate: [0] version (optional), serial, signature algorithm, issuer, validity, subject.
  std::vector<Der> fields;
  for (std::size_t at = tbs->begin; at < tbs->end && fields.size() < 6;) {
    const auto f = ReadDer(der, at, tbs->end);
    if (!f) return std::nullopt;
    if (!(fields.empty() && f->tag == 0xa0)) fields.push_back(*f);
    at = f->next;
  }
  if (fields.size() < 5 || fields[3].tag != 0x30 || fields[4].tag != 0x30) return std::nullopt;
  const auto not_before = ReadDer(der, fields[3].begin, fields[3].end);
  if (!not_before) return std::nullopt;
  const auto not_after = ReadDer(der, not_before->next, fields[3].end);
  if (!not_after) return std::nullopt;
  CertificateInfo info;
  const auto subject = NameText(der, fields[4]);
  const auto until = DerTime(der, *not_after);
  if (!subject || !until) return std::nullopt;
  info.subject = *subject;
  info.not_after = *until;
  return info;
}

// Logs whether DDS Security is on for this process's Cyclone configuration, and as whom. Returns
// the identity's subject (RFC 2253), "" without security or when the certificate cannot be read.
std::string LogSecurity(spdlog::logger& log, const std::string& cyclone_config_file, std::uint32_t domain_id) {
  std::string source = cyclone_config_file;
  if (source.empty()) {
    const char* uri = std::getenv("CYCLONEDDS_URI");
    if (uri != nullptr) source = uri;
  }
  const std::string xml = ExpandEnv(CycloneConfigText(source));
  const auto security = ElementText(xml, "Security");
  if (!security) {
    log.info("DDS Security off: any participant on DDS domain {} can read and write framegraph's topics "
             "(docs/security.md turns it on)",
             domain_id);
    return {};
  }
  std::string certificate = ElementText(*security, "IdentityCertificate").value_or("");
  const std::size_t first = certificate.find_first_not_of(" \t\n\r");
  certificate = first == std::string::npos
                    ? std::string()
                    : certificate.substr(first, certificate.find_last_not_of(" \t\n\r") - first + 1);
  std::optional<std::string> pem;
  std::string where = certificate;
  if (certificate.rfind("data:,", 0) == 0) {
    pem = certificate.substr(6);
    where = "inline data: URI";
  } else if (certificate.rfind("file:", 0) == 0) {
    where = certificate.substr(5);
    pem = ReadFile(where);
  }
  const auto info = pem ? ReadCertificate(*pem) : std::nullopt;
  if (!info) {
    log.warn("DDS Security on, but the identity certificate '{}' could not be read here to name the identity",
             where);
    return {};
  }
  char until[32];
  std::tm tm{};
  gmtime_r(&info->not_after, &tm);
  std::strftime(until, sizeof until, "%Y-%m-%d %H:%M:%S", &tm);
  log.info("DDS Security on: identity {} (certificate {}, valid until {} UTC)", info->subject, where, until);
  const double days_left = std::difftime(info->not_after, std::time(nullptr)) / 86400.0;
  if (days_left < 30) {
    log.warn("DDS Security: the identity certificate {} (docs/security.md, rotation)",
             days_left < 0 ? "has expired"
                           : "expires in " + std::to_string(static_cast<int>(days_left * 24)) + " hours");
  }
  return info->subject;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"framegraphd: the framegraph transform service over Cyclone DDS"};
  std::string config_path;
  int domain = -1;
  std::string log_level;
  std::string cyclone_config;
  bool no_ros2 = false;
  std::string dispatch;
  std::string snapshot;
  bool discard_snapshot = false;
  std::string http;
  bool shm = false;
  std::string shm_instance;
  app.add_option("--config", config_path, "JSON configuration (proto/framegraph/config.proto)");
  app.add_option("--domain", domain, "DDS domain id (overrides the config)")->check(CLI::Range(0, 232));
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off (overrides the config)");
  app.add_option("--cyclone-config", cyclone_config, "Cyclone DDS XML file (overrides config and CYCLONEDDS_URI)");
  app.add_flag("--no-ros2", no_ros2, "do not subscribe to ROS 2 rt/tf and rt/tf_static");
  app.add_option("--dispatch", dispatch, "request dispatch: listener (the only one; waitset was removed)")
      ->check(CLI::IsMember({"listener"}));
  app.add_option("--snapshot", snapshot, "file of the durable state (overrides the config's snapshotPath)");
  app.add_flag("--discard-snapshot", discard_snapshot,
               "start without the snapshot even if one exists (the next save replaces it)");
  app.add_option("--http", http,
                 "serve /metrics, /healthz, /readyz and the status page on PORT (loopback) or IPV4:PORT "
                 "(overrides config http.listen; docs/operations.md)");
  app.add_flag("--shm", shm,
               "keep the frame graph in read-only shared memory for clients on this host (config "
               "shared_memory.enabled; docs/shared-memory.md)");
  app.add_option("--shm-instance", shm_instance,
                 "the segment's instance name, /dev/shm/framegraph.<domain>.<instance> (overrides "
                 "shared_memory.instance; default \"default\")");
  CLI11_PARSE(app, argc, argv);

  // Block the stop signals before any thread exists, so every thread (Cyclone's too) inherits the
  // mask and only sigwait below sees them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto server_log = std::make_shared<spdlog::logger>("framegraph.server", sink);
  auto transport_log = std::make_shared<spdlog::logger>("framegraph.transport", sink);
  try {
    framegraph::config::ServerConfig cfg;
    if (!config_path.empty()) cfg = framegraph::server::LoadConfigFile(config_path);
    if (domain >= 0) cfg.set_domain_id(static_cast<std::uint32_t>(domain));
    if (!cyclone_config.empty()) cfg.set_cyclone_config_file(cyclone_config);
    if (no_ros2) cfg.set_ros2_interop(false);
    if (!dispatch.empty()) cfg.set_request_dispatch(dispatch);
    if (!snapshot.empty()) cfg.set_snapshot_path(snapshot);
    if (discard_snapshot) cfg.set_discard_snapshot(true);
    if (shm) cfg.mutable_shared_memory()->set_enabled(true);
    if (!shm_instance.empty()) cfg.mutable_shared_memory()->set_instance(shm_instance);
    if (app.count("--http") > 0) {
      (void)framegraph::server::ParseListenAddress(http, "--http");  // "" would turn HTTP off silently
      cfg.mutable_http()->set_listen(http);
    }
    spdlog::level::level_enum level = ToSpdlog(cfg.log_level());
    if (!log_level.empty()) {
      level = spdlog::level::from_str(log_level);
      if (level == spdlog::level::off && log_level != "off") {
        std::fprintf(stderr, "framegraphd: unknown --log-level '%s'\n", log_level.c_str());
        return 2;
      }
    }
    server_log->set_level(level);
    transport_log->set_level(level);
    framegraph::transport::SetLogger(transport_log);
    const std::string subject = LogSecurity(*server_log, cfg.cyclone_config_file(), cfg.domain_id());

    framegraph::server::Server server(cfg, {server_log}, {subject});
    int sig = 0;
    sigwait(&stop_signals, &sig);
    server_log->info("signal {}: shutting down", sig);
    server.Stop();
  } catch (const std::exception& e) {
    server_log->error("{}", e.what());
    std::fprintf(stderr, "framegraphd: %s\n", e.what());
    return 1;
  }
  return 0;
}
