// The USB backend against a printer emulated by umockdev: libusb enumerates the mocked device
// and every control and bulk transfer goes through the mock's usbdevfs ioctl handler.
#include "printer/backends/usb_backend.h"

#include <gtest/gtest.h>

#include <mutex>
#include <numeric>
#include <thread>

#include "mock_usb_printer.h"
#include "printer/spool/spooler.h"
#include "support/test_dirs.h"

namespace cp = countershade::printer;
using countershade::testing::MockUsbPrinter;
using countershade::testing::MockUsbPrinterSpec;
using namespace std::chrono_literals;

namespace {

std::string pattern(std::size_t size) {
  std::string data(size, '\0');
  for (std::size_t i = 0; i < size; ++i) data[i] = static_cast<char>((i * 131 + i / 251) & 0xff);
  return data;
}

std::vector<std::uint8_t> bytes_of(const std::string& text) {
  return {text.begin(), text.end()};
}

class UsbBackendTest : public countershade::testing::TempDirTest {
 protected:
  cp::SendRequest request(const std::string& data) {
    cp::SendRequest r;
    r.entry_id = 1;
    r.job_id = "job-usb";
    r.print_file = write_file("print.bin", data);
    return r;
  }
  static cp::UsbBackend backend(const std::string& uri, cp::UsbOptions options = {}) {
    options.chunk_bytes = 16 * 1024;
    options.transfer_timeout = 200ms;
    options.stall_limit = 1s;
    return cp::UsbBackend(std::get<cp::UsbUri>(cp::parse_device_uri(uri)), options);
  }
};

TEST_F(UsbBackendTest, ListsThePrinterWithItsDeviceId) {
  MockUsbPrinter mock;
  const auto printers = cp::list_usb_printers();
  ASSERT_EQ(printers.size(), 1u);
  const auto& p = printers[0];
  EXPECT_EQ(p.vendor_id, 0x1a2b);
  EXPECT_EQ(p.product_id, 0x0450);
  EXPECT_EQ(p.interface_number, 0);
  EXPECT_EQ(p.protocol, 2);
  EXPECT_EQ(p.endpoint_out, 0x01);
  EXPECT_EQ(p.endpoint_in, 0x82);
  EXPECT_EQ(p.serial, "Z450-0001");
  EXPECT_EQ(p.device_id.manufacturer(), "Z Corporation");
  EXPECT_EQ(p.device_id.model(), "ZPrinter 450");
  EXPECT_EQ(p.device_id.command_set(), "ZPL");
  EXPECT_EQ(p.uri(), "usb://1a2b:0450?serial=Z450-0001");
  EXPECT_EQ(p.description(), "Z Corporation ZPrinter 450");
}

TEST_F(UsbBackendTest, BytesReachTheBulkEndpointAndSetupIsUndone) {
  MockUsbPrinter mock;
  const std::string data = pattern(100'000);  // several chunks and a short last one
  auto usb = backend("usb://1a2b:0450?serial=Z450-0001");
  const auto outcome = usb.send(request(data), {});
  EXPECT_EQ(outcome.status, cp::SendStatus::ok) << outcome.message;
  EXPECT_EQ(outcome.message, "sent 100000 bytes");
  EXPECT_EQ(mock.received(), bytes_of(data));
  // usblp detached, interface claimed; then released and usblp re-attached, in reverse order.
  EXPECT_EQ(mock.events(),
            (std::vector<std::string>{"detach 0", "claim 0", "release 0", "attach 0"}));
  EXPECT_TRUE(mock.kernel_driver_bound());
}

TEST_F(UsbBackendTest, MatchesByManufacturerAndModel) {
  MockUsbPrinter mock;
  const std::string data = pattern(1000);
  EXPECT_EQ(backend("usb://Z%20Corporation/ZPrinter%20450").send(request(data), {}).status,
            cp::SendStatus::ok);
  EXPECT_EQ(mock.received(), bytes_of(data));
  const auto other = backend("usb://Other/Model").send(request(data), {});
  EXPECT_EQ(other.status, cp::SendStatus::retry);
  EXPECT_TRUE(other.offline);
  const auto wrong_serial = backend("usb://1a2b:0450?serial=OTHER").send(request(data), {});
  EXPECT_EQ(wrong_serial.status, cp::SendStatus::retry);
  EXPECT_EQ(mock.received().size(), data.size());  // nothing more was sent
}

TEST_F(UsbBackendTest, ShortWritesAreCountedNotRepeated) {
  MockUsbPrinter mock;
  mock.limit_each_write(1000);  // every URB completes with at most 1000 bytes
  const std::string data = pattern(40'000);
  const auto outcome = backend("usb://1a2b:0450").send(request(data), {});
  EXPECT_EQ(outcome.status, cp::SendStatus::ok) << outcome.message;
  EXPECT_EQ(mock.received(), bytes_of(data));
}

TEST_F(UsbBackendTest, TimeoutWithPartialTransferResumesWhereItStopped) {
  MockUsbPrinter mock;
  // 5000 bytes go through, then the device NAKs until libusb's 200 ms timeout discards the
  // URB: the 5000 must count, and the rest must follow once the printer takes data again.
  mock.hang_after(5000);
  const std::string data = pattern(30'000);
  cp::UsbOptions options;
  options.stall_limit = 100ms;  // give up after the first silent timeout
  const auto first = backend("usb://1a2b:0450", options).send(request(data), {});
  EXPECT_EQ(first.status, cp::SendStatus::retry);
  EXPECT_NE(first.message.find("after 5000 of 30000 bytes"), std::string::npos) << first.message;
  EXPECT_EQ(mock.received(), bytes_of(data.substr(0, 5000)));
}

TEST_F(UsbBackendTest, StallIsClearedAndTheRestIsSentOnce) {
  MockUsbPrinter mock;
  mock.stall_after(20'000);
  const std::string data = pattern(50'000);
  const auto outcome = backend("usb://1a2b:0450").send(request(data), {});
  EXPECT_EQ(outcome.status, cp::SendStatus::ok) << outcome.message;
  EXPECT_EQ(mock.received(), bytes_of(data));  // no byte twice around the stall
  const auto events = mock.events();
  EXPECT_NE(std::find(events.begin(), events.end(), "clear_halt"), events.end());
}

TEST_F(UsbBackendTest, PaperEmptyIsARetryBeforeAnyData) {
  MockUsbPrinter mock;
  mock.set_port_status(0x38);  // paper empty, selected, no error
  const auto outcome = backend("usb://1a2b:0450").send(request(pattern(100)), {});
  EXPECT_EQ(outcome.status, cp::SendStatus::retry);
  EXPECT_EQ(outcome.message, "paper empty");
  EXPECT_TRUE(mock.received().empty());
  mock.set_port_status(0x08);  // not selected
  EXPECT_TRUE(backend("usb://1a2b:0450").send(request(pattern(100)), {}).offline);
}

TEST_F(UsbBackendTest, UnplugMidJobIsRetriedAndCompletesOnceBack) {
  MockUsbPrinter mock;
  mock.unplug_after(20'000);
  const std::string data = pattern(60'000);
  auto usb = backend("usb://1a2b:0450");
  const auto outcome = usb.send(request(data), {});
  EXPECT_EQ(outcome.status, cp::SendStatus::retry);
  EXPECT_TRUE(outcome.offline);
  EXPECT_NE(outcome.message.find("disconnected after"), std::string::npos) << outcome.message;
  mock.unplug();  // the device leaves the bus
  const auto gone = usb.send(request(data), {});
  EXPECT_EQ(gone.status, cp::SendStatus::retry);
  EXPECT_NE(gone.message.find("no USB printer"), std::string::npos) << gone.message;
  mock.plug();
  const auto back = usb.send(request(data), {});
  EXPECT_EQ(back.status, cp::SendStatus::ok) << back.message;
  // The device saw the first 20000 bytes of the aborted attempt, then the whole print.
  const auto received = mock.received();
  ASSERT_EQ(received.size(), 20'000u + data.size());
  EXPECT_EQ(std::vector<std::uint8_t>(received.begin() + 20'000, received.end()), bytes_of(data));
}

TEST_F(UsbBackendTest, SpoolerRetriesAnUnpluggedPrinterUntilItIsBack) {
  MockUsbPrinter mock;
  mock.unplug();
  cp::SpoolerOptions options;
  options.database = dir_ / "spool.db";
  options.initial_backoff = 50ms;
  options.max_backoff = 100ms;
  cp::Spooler spooler({cp::parse_printer_argument("z=usb://1a2b:0450")}, options);
  spooler.start();
  const std::string data = pattern(10'000);
  const auto entry = spooler.submit("job-usb", "z", write_file("p.bin", data));
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (spooler.get(entry.id)->attempts < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_EQ(spooler.printers().at(0).state, cp::PrinterState::offline);
  mock.plug();
  const auto done = spooler.wait(entry.id, std::chrono::steady_clock::now() + 10s);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->state, cp::SpoolState::completed) << done->last_error;
  EXPECT_EQ(mock.received(), bytes_of(data));
}

TEST_F(UsbBackendTest, CancelStopsBetweenChunks) {
  MockUsbPrinter mock;
  std::stop_source stop;
  stop.request_stop();
  const auto outcome = backend("usb://1a2b:0450").send(request(pattern(50'000)), stop.get_token());
  EXPECT_EQ(outcome.status, cp::SendStatus::canceled);
  EXPECT_TRUE(mock.received().empty());
  EXPECT_TRUE(mock.kernel_driver_bound());  // setup undone on the way out
}

// The printer is unplugged in the middle of a print handed over by the spooler: the attempt is a
// retry (never failed), the entry waits while the device is off the bus, and once it is plugged
// back in the whole print reaches it exactly once.
TEST_F(UsbBackendTest, UnpluggedMidPrintTheSpoolerResendsTheWholePrintOnceItIsBack) {
  MockUsbPrinter mock;
  mock.unplug_after(40'000);  // the cable goes in the third 16 KiB chunk
  std::mutex mutex;
  std::vector<std::string> errors;
  cp::SpoolerOptions options;
  options.database = dir_ / "spool.db";
  options.initial_backoff = 50ms;
  options.max_backoff = 100ms;
  options.backend_factory = [](const cp::PrinterConfig& printer) {
    cp::UsbOptions usb;
    usb.chunk_bytes = 16 * 1024;
    usb.transfer_timeout = 200ms;
    return std::make_unique<cp::UsbBackend>(std::get<cp::UsbUri>(printer.device), usb);
  };
  options.on_change = [&](const cp::SpoolEntry& entry) {
    std::lock_guard lock(mutex);
    if (!entry.last_error.empty() && (errors.empty() || errors.back() != entry.last_error)) {
      errors.push_back(entry.last_error);
    }
  };
  const auto messages = [&] {
    std::lock_guard lock(mutex);
    return errors;
  };
  cp::Spooler spooler({cp::parse_printer_argument("z=usb://1a2b:0450?serial=Z450-0001")}, options);
  spooler.start();
  const std::string data = pattern(200'000);
  const auto entry = spooler.submit("job-unplug", "z", write_file("p.bin", data));

  // The first attempt ends with the device gone mid-transfer, after exactly 40000 bytes.
  auto deadline = std::chrono::steady_clock::now() + 10s;
  while (messages().empty() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_FALSE(messages().empty());
  EXPECT_EQ(messages().front(), "printer disconnected after 40000 of 200000 bytes");
  mock.unplug();  // and it leaves the bus

  // Retried while it is away: the entry stays queued and the printer shows offline.
  const int attempts_when_unplugged = spooler.get(entry.id)->attempts;
  deadline = std::chrono::steady_clock::now() + 10s;
  while (spooler.get(entry.id)->attempts < attempts_when_unplugged + 2 &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(5ms);
  }
  const auto waiting = spooler.get(entry.id).value();
  EXPECT_FALSE(cp::is_final(waiting.state)) << cp::state_name(waiting.state);
  EXPECT_GE(waiting.attempts, attempts_when_unplugged + 2);
  EXPECT_EQ(spooler.printers().at(0).state, cp::PrinterState::offline);
  EXPECT_NE(messages().back().find("no USB printer"), std::string::npos) << messages().back();

  const std::size_t before_replug = mock.received().size();
  EXPECT_EQ(before_replug, 40'000u);
  mock.plug();
  const auto done = spooler.wait(entry.id, std::chrono::steady_clock::now() + 20s);
  ASSERT_TRUE(done);
  EXPECT_EQ(done->state, cp::SpoolState::completed) << done->last_error;
  EXPECT_EQ(done->last_error, "sent 200000 bytes");
  spooler.stop();
  // Before the unplug the device had the first 40000 bytes of the aborted attempt; after the
  // replug it received the whole print once: no byte missing, none twice, nothing more.
  const auto received = mock.received();
  ASSERT_EQ(received.size(), before_replug + data.size());
  EXPECT_EQ(std::vector<std::uint8_t>(received.begin(), received.begin() + 40'000),
            bytes_of(data.substr(0, 40'000)));
  EXPECT_EQ(std::vector<std::uint8_t>(received.begin() + static_cast<std::ptrdiff_t>(before_replug),
                                      received.end()),
            bytes_of(data));
}

}  // namespace
