// mc-fake-cameras: serves a frames file's images through Aravis GigE Vision
// fake cameras on loopback addresses (the test bed of mc-record), until
// SIGINT or SIGTERM.

#include <arv.h>
#include <signal.h>

#include <cstdio>

#include "core/util/tool_main.h"
#include "tools/mc-fake-cameras/fake_cameras.h"

// Old spellings (README "Flags"): still accepted, with a warning.
constexpr mc::FlagAlias kOldSpellings[] = {
    {"--trigger-poll", "--trigger-poll-hz"},
};

int main(int argc, char** argv) {
  mc::FakeCamerasOptions options;
  mc::CommonOptions common;
  CLI::App app(
      "Serves a frames file's images through GigE Vision fake cameras (Aravis) on loopback\n"
      "addresses the host owns, one image per trigger, until SIGINT or SIGTERM. Prints one\n"
      "line per camera on stdout when all are up: <id> <address> <device id> <W>x<H>.\n"
      "Example (as root):\n"
      "  ip addr add 127.0.0.2/32 dev lo; ip addr add 127.0.0.3/32 dev lo\n"
      "  mc-fake-cameras trial.frames.h5 --camera cam01 --camera cam02 --first-address 127.0.0.2",
      "mc-fake-cameras");
  mc::AddCommonOptions(app, &common);
  app.add_option("frames", options.frames_path, "The frames file to serve")->required();
  app.add_option("--camera", options.cameras, "A camera id of the file to serve (default: all)")
      ->allow_extra_args(false);
  app.add_option("--address", options.addresses, "One IPv4 address per camera, in order")
      ->allow_extra_args(false);
  app.add_option("--first-address", options.first_address,
                 "Without --address: the first camera's address; the next ones follow it")
      ->capture_default_str();
  app.add_option("--serial-prefix", options.serial_prefix,
                 "Prepended to each camera id to make its serial (device id Aravis-Fake-<serial>)");
  app.add_option("--max-frames", options.max_frames,
                 "Images kept in memory per camera; image n is frame n modulo this")
      ->capture_default_str();
  app.add_option("--trigger-poll-hz", options.trigger_poll_hz,
                 "How often (Hz) a camera looks for a software trigger")
      ->capture_default_str();
  app.add_option("--kill-after", options.kill_after_frames,
                 "SIGKILL this process after serving N images from one camera (0: never)")
      ->capture_default_str();

  return mc::RunTool(app, argc, argv, &common, kOldSpellings, [&] {
    // Block the stop signals before Aravis starts its threads, so that only
    // sigwait below receives them.
    sigset_t stop;
    sigemptyset(&stop);
    sigaddset(&stop, SIGINT);
    sigaddset(&stop, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stop, nullptr);
    {
      mc::FakeCameras cameras(options);
      for (const mc::FakeCameraInfo& camera : cameras.cameras()) {
        std::printf("%s %s %s %dx%d\n", camera.id.c_str(), camera.address.c_str(),
                    camera.device_id.c_str(), camera.width, camera.height);
      }
      std::fflush(stdout);
      int received = 0;
      sigwait(&stop, &received);
    }
    arv_shutdown();
  });
}
