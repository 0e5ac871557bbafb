// The dashboard in a real browser against a live small fleet: Debian's chromium, headless,
// driven over the DevTools protocol on a pipe (--remote-debugging-pipe: no port, no extra
// package). The page must show every robot, take a request through its form and follow it to
// completed, and fit a phone's width; screenshots of both sizes are written beside the run
// (HMR_TEST_RUN_DIR/dashboard-*.png) as the test's artifacts.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "fleet_harness.hpp"

namespace hmr::test {
namespace {

using nlohmann::json;

std::string base64_decode(const std::string& text) {
  static const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned bits = 0;
  int count = 0;
  for (const char c : text) {
    const auto at = alphabet.find(c);
    if (at == std::string::npos) continue;  // '=' padding, line breaks
    bits = (bits << 6) | static_cast<unsigned>(at);
    count += 6;
    if (count >= 8) {
      count -= 8;
      out += static_cast<char>((bits >> count) & 0xFF);
    }
  }
  return out;
}

// One headless chromium, one page, commands over the DevTools pipe: messages are JSON, each
// ended by a NUL byte; the browser reads fd 3 and writes fd 4.
class Browser {
 public:
  explicit Browser(const std::filesystem::path& profile) {
    int to_browser[2], from_browser[2];
    if (::pipe2(to_browser, O_CLOEXEC) != 0 || ::pipe2(from_browser, O_CLOEXEC) != 0)
      throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(to_browser[0], 3);
      ::dup2(from_browser[1], 4);
      const int log = ::open((profile.string() + ".log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (log >= 0) {
        ::dup2(log, 1);
        ::dup2(log, 2);
      }
      const std::string user_data = "--user-data-dir=" + profile.string();
      // --no-sandbox: the test may run as root (CI, containers), where chromium's sandbox refuses.
      ::execlp("chromium", "chromium", "--headless=new", "--remote-debugging-pipe", "--no-sandbox", "--disable-gpu",
               "--no-first-run", "--disable-extensions", "--disable-dev-shm-usage", user_data.c_str(),
               "about:blank", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(to_browser[0]);
    ::close(from_browser[1]);
    out_ = to_browser[1];
    in_ = from_browser[0];
    const json target = call("Target.createTarget", {{"url", "about:blank"}});
    session_ = call("Target.attachToTarget", {{"targetId", target["targetId"]}, {"flatten", true}})["sessionId"];
    page("Page.enable");
    page("Runtime.enable");
  }
  ~Browser() {
    if (out_ >= 0) ::close(out_);
    if (in_ >= 0) ::close(in_);
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  Browser(const Browser&) = delete;
  Browser& operator=(const Browser&) = delete;

  // A command to the page; its result, or a runtime_error with the browser's message.
  json page(const std::string& method, const json& params = json::object()) { return call(method, params, session_); }

  // The value of a JavaScript expression on the page.
  json eval(const std::string& expression) {
    const json r = page("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
    if (r.contains("exceptionDetails")) throw std::runtime_error("on the page: " + r["exceptionDetails"].dump());
    return r["result"].value("value", json());
  }

  void size(int width, int height, bool mobile) {
    page("Emulation.setDeviceMetricsOverride",
         {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", mobile}});
  }

  void screenshot(const std::filesystem::path& file) {
    const json shot = page("Page.captureScreenshot", {{"format", "png"}, {"captureBeyondViewport", true}});
    std::ofstream(file, std::ios::binary) << base64_decode(shot["data"].get<std::string>());
  }

 private:
  json call(const std::string& method, const json& params, const std::string& session = {}) {
    json message = {{"id", ++next_id_}, {"method", method}, {"params", params}};
    if (!session.empty()) message["sessionId"] = session;
    const std::string text = message.dump() + '\0';
    for (std::size_t sent = 0; sent < text.size();) {
      const ssize_t n = ::write(out_, text.data() + sent, text.size() - sent);
      if (n <= 0) throw std::runtime_error("the browser's pipe is closed (see its log beside the profile)");
      sent += static_cast<std::size_t>(n);
    }
    for (;;) {  // events come in between; the answer carries our id
      const json reply = read_message();
      if (reply.value("id", -1) != next_id_) continue;
      if (reply.contains("error")) throw std::runtime_error(method + ": " + reply["error"].dump());
      return reply["result"];
    }
  }
  json read_message() {
    for (;;) {
      if (const auto end = buffer_.find('\0'); end != std::string::npos) {
        const std::string one = buffer_.substr(0, end);
        buffer_.erase(0, end + 1);
        return json::parse(one);
      }
      char chunk[65536];
      const ssize_t n = ::read(in_, chunk, sizeof chunk);
      if (n <= 0) throw std::runtime_error("the browser closed its pipe (see its log beside the profile)");
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  pid_t pid_ = -1;
  int out_ = -1, in_ = -1;
  int next_id_ = 0;
  std::string session_, buffer_;
};

// Polls `expression` on the page until it is true, up to `timeout`.
bool page_shows(Browser& browser, const std::string& expression, std::chrono::milliseconds timeout) {
  return eventually(
      [&] {
        try {
          return browser.eval(expression) == true;
        } catch (const std::runtime_error&) {
          return false;  // the page is still loading: no context to evaluate in yet
        }
      },
      timeout, std::chrono::milliseconds(200));
}

TEST(DashboardBrowser, ShowsEveryRobotFollowsASubmittedRequestToCompletedAndFitsAPhone) {
  RunningFleet fleet("dashboard_browser", 1, 20.0);
  ASSERT_TRUE(fleet.up(std::chrono::seconds(90))) << "the fleet did not come up; logs in " << fleet.dir();
  const std::size_t robots = fleet.fleet().robot_count();
  Browser browser(fleet.dir() / "chromium-profile");
  browser.size(1280, 900, false);
  const std::string url = "http://127.0.0.1:" + std::to_string(fleet.port()) + "/#token=" + fleet.token();
  browser.page("Page.navigate", {{"url", url}});

  // Every robot listed, and drawn on the map at a position.
  ASSERT_TRUE(page_shows(browser, "document.querySelectorAll('#robots li').length === " + std::to_string(robots),
                         std::chrono::seconds(30)))
      << browser.eval("document.body.innerText");
  ASSERT_TRUE(page_shows(browser, "Number(document.querySelector('#map').dataset.drawn) === " + std::to_string(robots),
                         std::chrono::seconds(10)));
  EXPECT_EQ(browser.eval("document.querySelector('#link').dataset.state"), "live");

  // A request through the form, as a nurse would: pick, type, submit.
  browser.eval(R"((() => {
    const f = document.querySelector('#submit-form');
    f.elements.pickup.value = 'Pharmacy';
    f.elements.dropoff.value = 'ICU';
    f.elements.type.value = 'T1';
    f.elements.demand_kg.value = '2';
    f.elements.deadline_in_s.value = '900';
    f.elements.constraint.value = 'soft';
    document.querySelector('#submit-button').click();
    return true;
  })())");
  ASSERT_TRUE(page_shows(browser, "/Request #\\d+ accepted/.test(document.querySelector('#message').textContent)",
                         std::chrono::seconds(10)))
      << browser.eval("document.querySelector('#message').textContent");
  const int id = std::stoi(
      browser.eval("document.querySelector('#message').textContent.match(/#(\\d+)/)[1]").get<std::string>());
  const std::string row = "document.querySelector('[data-request=\"" + std::to_string(id) + "\"]')";
  EXPECT_TRUE(page_shows(browser, row + "?.dataset.status === 'in_progress'", std::chrono::seconds(30)))
      << browser.eval(row + "?.dataset.status");
  browser.screenshot(fleet.dir() / "dashboard-wide.png");
  EXPECT_TRUE(page_shows(browser, row + "?.dataset.status === 'completed'", std::chrono::seconds(120)))
      << browser.eval(row + "?.dataset.status");
  // What the page shows is what the server holds.
  EXPECT_EQ(fleet.get("/api/v1/requests/" + std::to_string(id))["status"], "completed");

  // A phone: the same page, nothing wider than the screen.
  browser.size(390, 844, true);
  browser.page("Page.reload");
  ASSERT_TRUE(page_shows(browser, "document.querySelectorAll('#robots li').length === " + std::to_string(robots),
                         std::chrono::seconds(30)));
  ASSERT_TRUE(page_shows(browser, row + "?.dataset.status === 'completed'", std::chrono::seconds(10)));
  EXPECT_EQ(browser.eval("document.documentElement.scrollWidth <= window.innerWidth"), true)
      << "the page is " << browser.eval("document.documentElement.scrollWidth") << " px wide on a 390 px screen";
  EXPECT_EQ(browser.eval("document.querySelector('#submit-form').getBoundingClientRect().right <= window.innerWidth"),
            true);
  browser.screenshot(fleet.dir() / "dashboard-phone.png");
  EXPECT_TRUE(fleet.exited().empty());
}

}  // namespace
}  // namespace hmr::test
