#pragma once
// USB printer-class backend (libusb-1.0), behaving like CUPS's libusb backend: it finds
// interfaces of class 7 / subclass 1 / protocol 1 (unidirectional) or 2 (bidirectional) with a
// bulk OUT endpoint, reads the IEEE-1284 device ID (GET_DEVICE_ID), detaches a bound kernel
// driver (usblp), claims the interface, checks GET_PORT_STATUS, sends the print on bulk OUT in
// chunks with timeouts, and undoes the setup in reverse order in a destructor.
//
// Partial writes are counted, so a timeout or a stall never resends bytes the device already
// took. A device that disappears, is not there, is offline, out of paper or in error is a retry:
// the spooler sends the whole print again later. A libusb context is made per operation, so a
// replugged device is found again.

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "printer/backends/backend.h"
#include "printer/backends/device_id.h"

namespace countershade::printer {

/// IEEE-1284 port status bits (GET_PORT_STATUS, USB printer class 1.1, section 4.2.2).
struct PortStatus {
  std::uint8_t raw = 0;
  bool paper_empty() const { return (raw & 0x20) != 0; }
  bool selected() const { return (raw & 0x10) != 0; }
  bool error() const { return (raw & 0x08) == 0; }  // the bit is "not error"
  /// Empty when ready; otherwise why not ("paper empty", "not selected", "error").
  std::string problem() const;
};

struct UsbPrinterInfo {
  int bus = 0, address = 0;
  std::uint16_t vendor_id = 0, product_id = 0;
  std::string manufacturer, product, serial;  // string descriptors
  int interface_number = 0, alt_setting = 0, protocol = 0;
  std::uint8_t endpoint_out = 0;
  std::optional<std::uint8_t> endpoint_in;
  std::string device_id_text;  // raw 1284 device ID, empty when it could not be read
  DeviceId device_id;
  /// "usb://VID:PID?serial=S" (serial from the descriptor or the device ID's SN).
  std::string uri() const;
  /// Human-readable "MFG MDL", from the device ID or the string descriptors.
  std::string description() const;
};

/// Every printer-class interface libusb sees; device IDs read where the device allows opening.
/// Throws IoError when libusb cannot be initialised.
std::vector<UsbPrinterInfo> list_usb_printers();

/// Does a device match a configured URI (VID:PID or MFG/MDL, then serial, then interface)?
bool matches(const UsbUri& uri, const UsbPrinterInfo& info);

struct UsbOptions {
  std::size_t chunk_bytes = std::size_t{64} * 1024;
  std::chrono::milliseconds transfer_timeout{5'000};  // one bulk transfer
  /// A mid-job printer that accepts nothing for this long is given up on (retry).
  std::chrono::milliseconds stall_limit{120'000};
  std::chrono::milliseconds control_timeout{2'000};
  int max_clear_halts = 3;  // consecutive stalls without progress before giving up
};

class UsbBackend : public Backend {
 public:
  explicit UsbBackend(UsbUri uri, UsbOptions options = {});
  SendOutcome send(const SendRequest& request, std::stop_token stop) override;

 private:
  UsbUri uri_;
  UsbOptions options_;
};

}  // namespace countershade::printer
