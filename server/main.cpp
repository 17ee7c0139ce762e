// countershade-server: the HTTP job service. Thin: configuration, signals, the Server.
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>

#include "server/config.h"
#include "server/jobs/engine_adapter.h"
#include "server/log.h"
#include "server/server.h"

int main(int argc, char** argv) {
  using namespace countershade::server;
  try {
    auto config = config_from_command_line(argc, argv);
    Server server(std::move(config), make_engine_adapter());
    server.start();
    std::printf("countershade-server listening on %s\n", server.url().c_str());
    std::fflush(stdout);
    boost::asio::io_context signals_context;
    boost::asio::signal_set signals(signals_context, SIGINT, SIGTERM);
    signals.async_wait([](const boost::system::error_code&, int signal_number) {
      log_line("info", std::string("signal ") + (signal_number == SIGINT ? "SIGINT" : "SIGTERM") +
                           ": stopping");
    });
    signals_context.run();
    server.stop();
    return 0;
  } catch (const ConfigError& e) {
    std::cerr << "countershade-server: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "countershade-server: " << e.what() << "\n";
    return 1;
  }
}
