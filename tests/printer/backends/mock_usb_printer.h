#pragma once
// A USB printer-class device (class 7, subclass 1, protocol 2) inside a umockdev testbed, so that
// the real libusb enumerates it and talks to it through emulated usbdevfs ioctls. The process
// must run with libumockdev-preload.so (ctest registers these tests under umockdev-wrapper).
//
// What it emulates: sysfs attributes and descriptors (device, configuration, interface, bulk OUT
// 0x01 and bulk IN 0x82), string descriptors (manufacturer, product, serial), the class requests
// GET_DEVICE_ID and GET_PORT_STATUS, kernel driver (usblp) detach and re-attach, interface claim
// and release, and bulk OUT URBs whose bytes are recorded. Faults: a stall (EPIPE) after N bytes,
// partial completions, URBs that never complete (so libusb times out and discards them), and
// unplug (every ioctl fails with ENODEV and the device leaves the testbed).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace countershade::testing {

struct MockUsbPrinterSpec {
  std::uint16_t vendor_id = 0x1a2b;
  std::uint16_t product_id = 0x0450;
  std::string manufacturer = "Z Corporation";
  std::string product = "ZPrinter 450";
  std::string serial = "Z450-0001";
  std::string device_id = "MFG:Z Corporation;MDL:ZPrinter 450;CMD:ZPL;CLS:PRINTER;SN:Z450-0001;";
  bool kernel_driver_bound = true;  // usblp holds the interface until detached
};

class MockUsbPrinter {
 public:
  explicit MockUsbPrinter(MockUsbPrinterSpec spec = {});
  ~MockUsbPrinter();
  MockUsbPrinter(const MockUsbPrinter&) = delete;
  MockUsbPrinter& operator=(const MockUsbPrinter&) = delete;

  /// Bytes that reached the bulk OUT endpoint, in order.
  std::vector<std::uint8_t> received() const;
  /// Driver, claim and URB events in order: "detach 0", "claim 0", "release 0", "attach 0".
  std::vector<std::string> events() const;
  bool kernel_driver_bound() const;

  /// Bulk OUT accepts this many more bytes, then the endpoint stalls (EPIPE) until cleared.
  void stall_after(std::size_t bytes);
  /// Each bulk OUT URB completes with at most this many bytes (a short write).
  void limit_each_write(std::size_t bytes);
  /// Bulk OUT accepts this many more bytes, then URBs stay in flight (the host times out).
  void hang_after(std::size_t bytes);
  /// Unplugs after this many more bulk OUT bytes: ENODEV from then on, device removed.
  void unplug_after(std::size_t bytes);
  void unplug();
  /// Plugs the device back in (fresh state except the received bytes).
  void plug();
  void set_port_status(std::uint8_t status);

  struct State;

 private:
  void add_device();

  std::unique_ptr<State> state_;
};

}  // namespace countershade::testing
