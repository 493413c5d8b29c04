// TLS (with certificates the test makes), mutual TLS, tokens and per-client ownership,
// through the real daemon and the real client.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "../command_run.h"
#include "daemon_process.h"
#include "isocorr/mesh/procedural_shapes.h"

namespace isocorr {
namespace {

namespace fs = std::filesystem;
using testing::Daemon;

using Outcome = testing::CommandResult;

class Security : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("isocorr_security_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    std::ofstream(path("san.ext")) << "subjectAltName=DNS:localhost,IP:127.0.0.1\n";
    const std::string script =
        "set -e; cd '" + dir_.string() + "';"
        "openssl req -x509 -newkey rsa:2048 -nodes -keyout ca.key -out ca.pem -days 2 -subj '/CN=isocorr test CA' 2>/dev/null;"
        "openssl req -newkey rsa:2048 -nodes -keyout server.key -out server.csr -subj '/CN=localhost' 2>/dev/null;"
        "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out server.pem -days 2 -extfile san.ext 2>/dev/null;"
        "openssl req -newkey rsa:2048 -nodes -keyout client.key -out client.csr -subj '/CN=alice' 2>/dev/null;"
        "openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -out client.pem -days 2 2>/dev/null";
    ASSERT_EQ(std::system(("bash -c \"" + script + "\"").c_str()), 0) << "openssl failed";
    std::ofstream(path("tokens")) << "# test clients\nalice alice-token-0123456789\nbob bob-token-abcdefghijkl\n";
    std::ofstream(path("a.off")) << testing::off_bytes(make_creature({.subdivisions = 2}));
    std::ofstream(path("b.off")) << testing::off_bytes(make_creature({.subdivisions = 2, .pose = 0.5}));
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string path(const std::string& n) { return (dir_ / n).string(); }
  static Outcome run(const std::vector<std::string>& args) {
    return testing::run_command(ISOCORR_BINARY, args, dir_);
  }
  static std::vector<std::string> tls(const std::string& server, bool client_cert = true) {
    std::vector<std::string> a = {"--server", server, "--tls-ca", path("ca.pem")};
    if (client_cert) {
      a.insert(a.end(), {"--tls-cert", path("client.pem"), "--tls-key", path("client.key")});
    }
    return a;
  }
  static std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  }
  static inline fs::path dir_;
};

TEST_F(Security, TokensAndOwnershipOverMutualTls) {
  Daemon d({"--tls-cert", path("server.pem"), "--tls-key", path("server.key"), "--tls-client-ca", path("ca.pem"),
            "--tokens", path("tokens")});
  ASSERT_TRUE(d.started()) << d.log();
  const std::string server = "localhost:" + std::to_string(d.port());
  // Alice submits; only Alice sees the job.
  Outcome submit = run(with(tls(server), {"--token", "alice-token-0123456789", "submit", path("a.off"), path("b.off"),
                                          "-n", "20"}));
  ASSERT_EQ(submit.code, 0) << submit.err;
  const std::string id = submit.out.substr(0, submit.out.find('\n'));
  Outcome mine = run(with(tls(server), {"--token", "alice-token-0123456789", "watch", id, "-q"}));
  EXPECT_EQ(mine.code, 0) << mine.err;
  Outcome theirs = run(with(tls(server), {"--token", "bob-token-abcdefghijkl", "get", id}));
  EXPECT_EQ(theirs.code, 4) << theirs.err;  // NOT_FOUND: another client's job is unknown
  Outcome cancel = run(with(tls(server), {"--token", "bob-token-abcdefghijkl", "cancel", id}));
  EXPECT_EQ(cancel.code, 4);
  Outcome list = run(with(tls(server), {"--token", "bob-token-abcdefghijkl", "list"}));
  EXPECT_EQ(list.code, 0);
  EXPECT_EQ(list.out.find(id), std::string::npos);
  // No token, a wrong token: UNAUTHENTICATED (exit 9). Health stays open.
  EXPECT_EQ(run(with(tls(server), {"list"})).code, 9);
  EXPECT_EQ(run(with(tls(server), {"--token", "not-a-real-token-000", "list"})).code, 9);
  Outcome health = run(with(tls(server), {"health"}));
  EXPECT_EQ(health.code, 0) << health.err;
  // Without a client certificate, or without TLS, nothing gets through.
  EXPECT_NE(run(with(tls(server, false), {"--token", "alice-token-0123456789", "list"})).code, 0);
  EXPECT_EQ(run({"--server", server, "--token", "alice-token-0123456789", "list"}).code, 5);
}

TEST_F(Security, BadTokenFilesStopStartUp) {
  std::ofstream(path("short_tokens")) << "carol short\n";
  Daemon d({"--tokens", path("short_tokens")});
  EXPECT_FALSE(d.started());
  EXPECT_EQ(d.wait_exit(), 1);
  EXPECT_NE(d.log().find("at least 16 characters"), std::string::npos) << d.log();
}

}  // namespace
}  // namespace isocorr
