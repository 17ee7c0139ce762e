#include "printer/backends/usb_backend.h"

#include <libusb.h>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cstdio>
#include <fstream>
#include <memory>
#include <variant>

#include "engine/base/errors.h"

namespace countershade::printer {
namespace {

using SteadyClock = std::chrono::steady_clock;

constexpr std::uint8_t kPrinterClass = 7;
constexpr std::uint8_t kPrinterSubclass = 1;
constexpr std::uint8_t kClassInterfaceIn = 0xa1;  // class request, interface recipient, IN
constexpr std::uint8_t kGetDeviceId = 0;
constexpr std::uint8_t kGetPortStatus = 1;

std::string usb_error(int code) {
  return libusb_strerror(static_cast<libusb_error>(code));
}

std::string lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

class Context {
 public:
  Context() {
    if (const int r = libusb_init(&ctx_); r != 0) throw IoError("libusb_init: " + usb_error(r));
  }
  ~Context() { libusb_exit(ctx_); }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  libusb_context* get() const { return ctx_; }

 private:
  libusb_context* ctx_ = nullptr;
};

class DeviceList {
 public:
  explicit DeviceList(const Context& ctx) {
    const ssize_t n = libusb_get_device_list(ctx.get(), &list_);
    if (n < 0) throw IoError("libusb_get_device_list: " + usb_error(static_cast<int>(n)));
    count_ = static_cast<std::size_t>(n);
  }
  ~DeviceList() { libusb_free_device_list(list_, 1); }
  DeviceList(const DeviceList&) = delete;
  DeviceList& operator=(const DeviceList&) = delete;
  std::span<libusb_device*> devices() const { return {list_, count_}; }

 private:
  libusb_device** list_ = nullptr;
  std::size_t count_ = 0;
};

// An open device, and optionally its claimed printer interface. The destructor undoes the
// setup in reverse order: release the interface, re-attach the kernel driver, close.
class OpenDevice {
 public:
  OpenDevice(libusb_device* device, int& error) {
    error = libusb_open(device, &handle_);
    if (error != 0) handle_ = nullptr;
  }
  ~OpenDevice() {
    if (handle_ == nullptr) return;
    if (claimed_) libusb_release_interface(handle_, interface_);
    if (detached_) libusb_attach_kernel_driver(handle_, interface_);
    libusb_close(handle_);
  }
  OpenDevice(const OpenDevice&) = delete;
  OpenDevice& operator=(const OpenDevice&) = delete;

  libusb_device_handle* handle() const { return handle_; }

  /// Detaches a bound kernel driver and claims the interface; returns a libusb error code.
  int claim(int interface_number, int alt_setting) {
    interface_ = interface_number;
    if (libusb_kernel_driver_active(handle_, interface_number) == 1) {
      if (const int r = libusb_detach_kernel_driver(handle_, interface_number); r != 0) return r;
      detached_ = true;
    }
    if (const int r = libusb_claim_interface(handle_, interface_number); r != 0) return r;
    claimed_ = true;
    if (alt_setting != 0)
      return libusb_set_interface_alt_setting(handle_, interface_number, alt_setting);
    return 0;
  }

 private:
  libusb_device_handle* handle_ = nullptr;
  int interface_ = 0;
  bool detached_ = false;
  bool claimed_ = false;
};

std::string string_descriptor(libusb_device_handle* handle, std::uint8_t index) {
  if (index == 0) return {};
  unsigned char text[256];
  const int n = libusb_get_string_descriptor_ascii(handle, index, text, sizeof text);
  if (n <= 0) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(n));
}

std::string read_device_id(libusb_device_handle* handle, const UsbPrinterInfo& info,
                           std::chrono::milliseconds timeout) {
  std::vector<unsigned char> reply(4096);
  const auto index = static_cast<std::uint16_t>((info.interface_number << 8) | info.alt_setting);
  const int n = libusb_control_transfer(handle, kClassInterfaceIn, kGetDeviceId, 0, index,
                                        reply.data(), static_cast<std::uint16_t>(reply.size()),
                                        static_cast<unsigned>(timeout.count()));
  if (n < 0) return {};
  return device_id_from_reply(std::span(reply.data(), static_cast<std::size_t>(n))).value_or("");
}

std::optional<PortStatus> read_port_status(libusb_device_handle* handle, int interface_number,
                                           std::chrono::milliseconds timeout) {
  unsigned char status = 0;
  const int n = libusb_control_transfer(handle, kClassInterfaceIn, kGetPortStatus, 0,
                                        static_cast<std::uint16_t>(interface_number), &status, 1,
                                        static_cast<unsigned>(timeout.count()));
  if (n != 1) return std::nullopt;  // many devices do not implement it
  return PortStatus{status};
}

// The printer-class interface of a device (bidirectional preferred, as CUPS does), if any.
std::optional<UsbPrinterInfo> printer_interface(libusb_device* device) {
  libusb_device_descriptor desc{};
  if (libusb_get_device_descriptor(device, &desc) != 0) return std::nullopt;
  libusb_config_descriptor* config = nullptr;
  if (libusb_get_active_config_descriptor(device, &config) != 0 &&
      libusb_get_config_descriptor(device, 0, &config) != 0) {
    return std::nullopt;
  }
  std::optional<UsbPrinterInfo> best;
  for (int i = 0; i < config->bNumInterfaces; ++i) {
    const libusb_interface& interface = config->interface[i];
    for (int a = 0; a < interface.num_altsetting; ++a) {
      const libusb_interface_descriptor& alt = interface.altsetting[a];
      if (alt.bInterfaceClass != kPrinterClass || alt.bInterfaceSubClass != kPrinterSubclass ||
          (alt.bInterfaceProtocol != 1 && alt.bInterfaceProtocol != 2)) {
        continue;
      }
      UsbPrinterInfo info;
      for (int e = 0; e < alt.bNumEndpoints; ++e) {
        const libusb_endpoint_descriptor& ep = alt.endpoint[e];
        if ((ep.bmAttributes & LIBUSB_TRANSFER_TYPE_MASK) != LIBUSB_TRANSFER_TYPE_BULK) continue;
        if ((ep.bEndpointAddress & LIBUSB_ENDPOINT_DIR_MASK) == LIBUSB_ENDPOINT_OUT) {
          if (info.endpoint_out == 0) info.endpoint_out = ep.bEndpointAddress;
        } else if (!info.endpoint_in) {
          info.endpoint_in = ep.bEndpointAddress;
        }
      }
      if (info.endpoint_out == 0) continue;
      info.interface_number = alt.bInterfaceNumber;
      info.alt_setting = alt.bAlternateSetting;
      info.protocol = alt.bInterfaceProtocol;
      if (!best || (best->protocol != 2 && info.protocol == 2)) best = info;
    }
  }
  libusb_free_config_descriptor(config);
  if (best) {
    best->bus = libusb_get_bus_number(device);
    best->address = libusb_get_device_address(device);
    best->vendor_id = desc.idVendor;
    best->product_id = desc.idProduct;
  }
  return best;
}

void read_strings(libusb_device* device, libusb_device_handle* handle, UsbPrinterInfo& info,
                  std::chrono::milliseconds timeout) {
  libusb_device_descriptor desc{};
  libusb_get_device_descriptor(device, &desc);
  info.manufacturer = string_descriptor(handle, desc.iManufacturer);
  info.product = string_descriptor(handle, desc.iProduct);
  info.serial = string_descriptor(handle, desc.iSerialNumber);
  info.device_id_text = read_device_id(handle, info, timeout);
  info.device_id = parse_device_id(info.device_id_text);
}

}  // namespace

std::string PortStatus::problem() const {
  if (paper_empty()) return "paper empty";
  if (error()) return "printer reports an error";
  if (!selected()) return "printer not selected (offline)";
  return {};
}

std::string UsbPrinterInfo::uri() const {
  char ids[16];
  std::snprintf(ids, sizeof ids, "%04x:%04x", vendor_id, product_id);
  std::string text = std::string("usb://") + ids;
  const std::string sn = !serial.empty() ? serial : device_id.serial();
  if (!sn.empty()) text += "?serial=" + sn;
  return text;
}

std::string UsbPrinterInfo::description() const {
  const std::string mfg =
      !device_id.manufacturer().empty() ? device_id.manufacturer() : manufacturer;
  std::string mdl = !device_id.model().empty() ? device_id.model() : product;
  if (mfg.empty()) return mdl;
  return mdl.empty() ? mfg : mfg + " " + mdl;
}

bool matches(const UsbUri& uri, const UsbPrinterInfo& info) {
  if (uri.vendor_id && (*uri.vendor_id != info.vendor_id || *uri.product_id != info.product_id)) {
    return false;
  }
  if (!uri.manufacturer.empty() &&
      (lower(uri.manufacturer) != lower(info.device_id.manufacturer()) ||
       lower(uri.model) != lower(info.device_id.model()))) {
    return false;
  }
  if (!uri.serial.empty() && uri.serial != info.serial && uri.serial != info.device_id.serial()) {
    return false;
  }
  if (uri.interface_number && *uri.interface_number != info.interface_number) return false;
  return true;
}

std::vector<UsbPrinterInfo> list_usb_printers() {
  const Context ctx;
  const DeviceList list(ctx);
  std::vector<UsbPrinterInfo> printers;
  for (libusb_device* device : list.devices()) {
    auto info = printer_interface(device);
    if (!info) continue;
    int error = 0;
    const OpenDevice open(device, error);
    if (error == 0) read_strings(device, open.handle(), *info, std::chrono::milliseconds(1000));
    printers.push_back(std::move(*info));
  }
  return printers;
}

namespace {

// A connected printer interface that matches the URI, opened and claimed.
struct ClaimedPrinter {
  std::unique_ptr<OpenDevice> device;
  UsbPrinterInfo info;
};

// Opens and claims the first connected printer that matches the URI, or says why the attempt
// ends here. VID:PID is checked before opening; names and serials need the device's answers,
// so those are read only once the interface is claimed.
std::variant<ClaimedPrinter, SendOutcome> claim_matching_printer(
    const DeviceList& list, const UsbUri& uri, std::chrono::milliseconds control_timeout) {
  std::string why_not = "no USB printer matching the URI is connected";
  for (libusb_device* device : list.devices()) {
    auto info = printer_interface(device);
    if (!info) continue;
    if (uri.vendor_id &&
        (*uri.vendor_id != info->vendor_id || *uri.product_id != info->product_id)) {
      continue;
    }
    int error = 0;
    auto open = std::make_unique<OpenDevice>(device, error);
    if (error == LIBUSB_ERROR_ACCESS) {
      return SendOutcome::failed("permission denied opening USB device " + info->uri() +
                                 " (a udev rule or group must grant access)");
    }
    if (error != 0) {
      why_not = "cannot open USB device: " + usb_error(error);
      continue;
    }
    if (const int r = open->claim(info->interface_number, info->alt_setting); r != 0) {
      if (r == LIBUSB_ERROR_NO_DEVICE) return SendOutcome::retry("printer disconnected", true);
      return SendOutcome::retry("cannot claim the printer interface: " + usb_error(r));
    }
    read_strings(device, open->handle(), *info, control_timeout);
    if (!matches(uri, *info)) continue;
    return ClaimedPrinter{std::move(open), std::move(*info)};
  }
  return SendOutcome::retry(why_not, true);
}

// A printer that reports paper empty, an error or offline is a retry before any data goes out.
std::optional<SendOutcome> not_ready(const ClaimedPrinter& printer,
                                     std::chrono::milliseconds control_timeout) {
  const auto status =
      read_port_status(printer.device->handle(), printer.info.interface_number, control_timeout);
  if (!status) return std::nullopt;
  const std::string problem = status->problem();
  if (problem.empty()) return std::nullopt;
  return SendOutcome::retry(problem, problem.find("offline") != std::string::npos);
}

// Bytes the device has taken so far, and what the stall rules need to know about them.
struct WriteProgress {
  std::uint64_t sent = 0;
  std::uint64_t total = 0;
  SteadyClock::time_point last_progress = SteadyClock::now();
  int halts = 0;  // consecutive stalls without progress

  /// "S of T bytes", for messages about where an attempt ended.
  std::string counted() const {
    return std::to_string(sent) + " of " + std::to_string(total) + " bytes";
  }
};

// What a bulk transfer that did not complete means: go on offering the rest (nullopt) or end
// the attempt. A timeout waits up to the stall limit and a stall is cleared a few times, since
// both are normal for a printer that is busy.
std::optional<SendOutcome> after_transfer_error(int r, const ClaimedPrinter& printer,
                                                WriteProgress& progress,
                                                const UsbOptions& options) {
  if (r == LIBUSB_ERROR_TIMEOUT) {
    if (SteadyClock::now() - progress.last_progress < options.stall_limit) return std::nullopt;
    return SendOutcome::retry("printer accepted no data for " +
                              std::to_string(options.stall_limit.count() / 1000) + " s after " +
                              progress.counted());
  }
  if (r == LIBUSB_ERROR_PIPE) {
    if (++progress.halts > options.max_clear_halts) {
      return SendOutcome::retry("bulk endpoint keeps stalling after " + progress.counted());
    }
    libusb_clear_halt(printer.device->handle(), printer.info.endpoint_out);
    return std::nullopt;
  }
  if (r == LIBUSB_ERROR_NO_DEVICE) {
    return SendOutcome::retry("printer disconnected after " + progress.counted(), true);
  }
  return SendOutcome::retry("USB write failed after " + progress.counted() + ": " + usb_error(r));
}

// Offers one chunk until the device has taken all of it. Every byte the device took is counted
// and only the rest is offered again, so nothing reaches the printer twice.
std::optional<SendOutcome> write_chunk(const ClaimedPrinter& printer,
                                       std::span<unsigned char> chunk, WriteProgress& progress,
                                       const UsbOptions& options, const std::stop_token& stop) {
  std::size_t offset = 0;
  while (offset < chunk.size()) {
    if (stop.stop_requested()) return SendOutcome::canceled("canceled after " + progress.counted());
    int transferred = 0;
    const int length = static_cast<int>(std::min<std::size_t>(chunk.size() - offset, INT_MAX));
    const int r = libusb_bulk_transfer(printer.device->handle(), printer.info.endpoint_out,
                                       chunk.data() + offset, length, &transferred,
                                       static_cast<unsigned>(options.transfer_timeout.count()));
    if (transferred > 0) {
      offset += static_cast<std::size_t>(transferred);
      progress.sent += static_cast<std::uint64_t>(transferred);
      progress.last_progress = SteadyClock::now();
      progress.halts = 0;
    }
    if (r == 0) continue;
    if (auto outcome = after_transfer_error(r, printer, progress, options)) return outcome;
  }
  return std::nullopt;
}

// Streams the print file in chunks; an outcome when the attempt ends before the last byte.
std::optional<SendOutcome> write_print(std::ifstream& in, const ClaimedPrinter& printer,
                                       WriteProgress& progress, const UsbOptions& options,
                                       const std::stop_token& stop) {
  std::vector<unsigned char> chunk(options.chunk_bytes);
  while (progress.sent < progress.total) {
    in.read(reinterpret_cast<char*>(chunk.data()), static_cast<std::streamsize>(chunk.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    if (got == 0)
      return SendOutcome::failed("print file shrank while sending: " + progress.counted());
    if (auto outcome = write_chunk(printer, std::span(chunk.data(), got), progress, options, stop))
      return outcome;
  }
  return std::nullopt;
}

// The whole print went out; a problem the printer reports afterwards is noted, not an error.
SendOutcome completed(const ClaimedPrinter& printer, std::uint64_t sent,
                      std::chrono::milliseconds control_timeout) {
  std::string note = "sent " + std::to_string(sent) + " bytes";
  if (const auto status = read_port_status(printer.device->handle(), printer.info.interface_number,
                                           control_timeout)) {
    if (const std::string problem = status->problem(); !problem.empty())
      note += "; then: " + problem;
  }
  return SendOutcome::ok(note);
}

}  // namespace

UsbBackend::UsbBackend(UsbUri uri, UsbOptions options) : uri_(std::move(uri)), options_(options) {}

SendOutcome UsbBackend::send(const SendRequest& request, std::stop_token stop) {
  std::ifstream in(request.print_file, std::ios::binary | std::ios::ate);
  if (!in) return SendOutcome::failed("cannot read print file " + request.print_file.string());
  const auto total = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);

  std::optional<Context> ctx;
  try {
    ctx.emplace();
  } catch (const Error& e) {
    return SendOutcome::retry(e.what(), true);
  }
  const DeviceList list(*ctx);
  auto claimed = claim_matching_printer(list, uri_, options_.control_timeout);
  if (auto* outcome = std::get_if<SendOutcome>(&claimed)) return std::move(*outcome);
  const auto& printer = std::get<ClaimedPrinter>(claimed);

  if (auto outcome = not_ready(printer, options_.control_timeout)) return std::move(*outcome);
  WriteProgress progress{.total = total};
  if (auto outcome = write_print(in, printer, progress, options_, stop)) return std::move(*outcome);
  return completed(printer, progress.sent, options_.control_timeout);
}

}  // namespace countershade::printer
