#include "mock_usb_printer.h"

#include <errno.h>
#include <linux/ioctl.h>
#include <linux/usbdevice_fs.h>
#include <umockdev.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <limits>
#include <stdexcept>

namespace countershade::testing {
namespace {

constexpr std::uint8_t kBulkOut = 0x01;
constexpr std::uint8_t kBulkIn = 0x82;
constexpr const char* kDevNode = "/dev/bus/usb/001/002";

// Device, configuration, printer-class interface and its two bulk endpoints, as the kernel's
// sysfs "descriptors" attribute holds them (little-endian multi-byte fields).
std::vector<std::uint8_t> descriptors(const MockUsbPrinterSpec& spec) {
  const auto lo = [](std::uint16_t v) { return static_cast<std::uint8_t>(v & 0xff); };
  const auto hi = [](std::uint16_t v) { return static_cast<std::uint8_t>(v >> 8); };
  return {// device: USB 2.0, class per interface, 64-byte EP0, strings 1..3, one configuration
          18, 1, 0x00, 0x02, 0, 0, 0, 64, lo(spec.vendor_id), hi(spec.vendor_id),
          lo(spec.product_id), hi(spec.product_id), 0x00, 0x01, 1, 2, 3, 1,
          // configuration 1: 32 bytes in total, one interface, self-powered
          9, 2, 32, 0, 1, 1, 0, 0xc0, 50,
          // interface 0: class 7 (printer), subclass 1, protocol 2 (bidirectional), 2 endpoints
          9, 4, 0, 0, 2, 7, 1, 2, 0,
          // bulk OUT 0x01 and bulk IN 0x82, 512-byte packets
          7, 5, kBulkOut, 2, 0x00, 0x02, 0, 7, 5, kBulkIn, 2, 0x00, 0x02, 0};
}

std::string hex(const std::vector<std::uint8_t>& bytes) {
  std::string text;
  char digits[3];
  for (std::uint8_t b : bytes) {
    std::snprintf(digits, sizeof digits, "%02x", b);
    text += digits;
  }
  return text;
}

std::vector<std::uint8_t> string_descriptor(const std::string& ascii) {
  std::vector<std::uint8_t> out{static_cast<std::uint8_t>(2 + 2 * ascii.size()), 3};
  for (char c : ascii) {
    out.push_back(static_cast<std::uint8_t>(c));
    out.push_back(0);
  }
  return out;
}

}  // namespace

struct MockUsbPrinter::State {
  MockUsbPrinterSpec spec;
  UMockdevTestbed* testbed = nullptr;
  UMockdevIoctlBase* handler = nullptr;
  std::string syspath;
  bool present = false;

  mutable std::mutex mutex;
  std::vector<std::uint8_t> received;
  std::vector<std::string> events;
  bool driver_bound = true;
  bool unplugged = false;
  bool stalled = false;
  std::uint8_t port_status = 0x18;  // selected, no error, paper present
  std::size_t write_limit = std::numeric_limits<std::size_t>::max();
  std::optional<std::size_t> stall_budget, hang_budget, unplug_budget;
  std::deque<UMockdevIoctlData*> completed;  // URBs ready to reap (we hold a reference)
  std::deque<UMockdevIoctlData*> flying;     // URBs that will only end by discard

  ~State() {
    for (auto* d : completed) umockdev_ioctl_data_unref(d);
    for (auto* d : flying) umockdev_ioctl_data_unref(d);
  }

  // Answers one control request; nullopt stalls it.
  std::optional<std::vector<std::uint8_t>> control(const std::uint8_t* setup) {
    const std::uint8_t type = setup[0], request = setup[1];
    const std::uint16_t value = static_cast<std::uint16_t>(setup[2] | (setup[3] << 8));
    if (type == 0x80 && request == 6 && (value >> 8) == 3) {
      switch (value & 0xff) {
        case 0:
          return std::vector<std::uint8_t>{4, 3, 0x09, 0x04};
        case 1:
          return string_descriptor(spec.manufacturer);
        case 2:
          return string_descriptor(spec.product);
        case 3:
          return string_descriptor(spec.serial);
        default:
          return std::nullopt;
      }
    }
    if (type == 0xa1 && request == 0) {
      const std::size_t total = spec.device_id.size() + 2;
      std::vector<std::uint8_t> out{static_cast<std::uint8_t>(total >> 8),
                                    static_cast<std::uint8_t>(total & 0xff)};
      out.insert(out.end(), spec.device_id.begin(), spec.device_id.end());
      return out;
    }
    if (type == 0xa1 && request == 1) return std::vector<std::uint8_t>{port_status};
    return std::nullopt;
  }

  void submit_bulk_out(usbdevfs_urb* urb, const std::uint8_t* data, UMockdevIoctlData* urb_data) {
    if (stalled) {
      urb->status = -EPIPE;
      urb->actual_length = 0;
      completed.push_back(umockdev_ioctl_data_ref(urb_data));
      return;
    }
    std::size_t accept = std::min(static_cast<std::size_t>(urb->buffer_length), write_limit);
    bool hang = false, stall = false, unplug = false;
    for (auto* budget : {&stall_budget, &hang_budget, &unplug_budget}) {
      if (*budget && **budget <= accept) {
        accept = **budget;
        hang |= budget == &hang_budget;
        stall |= budget == &stall_budget;
        unplug |= budget == &unplug_budget;
      }
    }
    for (auto* budget : {&stall_budget, &hang_budget, &unplug_budget}) {
      if (*budget) **budget -= accept;
    }
    received.insert(received.end(), data, data + accept);
    urb->actual_length = static_cast<int>(accept);
    urb->status = 0;
    const bool short_write = accept < static_cast<std::size_t>(urb->buffer_length);
    if (stall && short_write) {
      stalled = true;
      stall_budget.reset();  // one stall; the host's CLEAR_FEATURE(HALT) ends it
      urb->status = -EPIPE;
    }
    if (unplug && short_write) {
      unplugged = true;
      urb->status = -ENODEV;
    }
    if (hang && short_write) {
      flying.push_back(umockdev_ioctl_data_ref(urb_data));
      return;
    }
    completed.push_back(umockdev_ioctl_data_ref(urb_data));
  }

  gboolean handle(UMockdevIoctlClient* client) {
    std::lock_guard lock(mutex);
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    const auto resolve = [&](std::size_t size) {
      return umockdev_ioctl_data_resolve(arg, 0, size, nullptr);
    };
    const bool reap = request == USBDEVFS_REAPURB || request == USBDEVFS_REAPURBNDELAY;
    // After an unplug the kernel still hands back URBs that had completed, then says ENODEV.
    if (unplugged && !(reap && !completed.empty())) {
      umockdev_ioctl_client_complete(client, -1, ENODEV);
      return TRUE;
    }
    switch (request) {
      case USBDEVFS_GET_CAPABILITIES: {
        UMockdevIoctlData* d = resolve(sizeof(std::uint32_t));
        const std::uint32_t caps = USBDEVFS_CAP_BULK_CONTINUATION |
                                   USBDEVFS_CAP_NO_PACKET_SIZE_LIM |
                                   USBDEVFS_CAP_REAP_AFTER_DISCONNECT | USBDEVFS_CAP_ZERO_PACKET;
        std::memcpy(d->data, &caps, sizeof caps);
        umockdev_ioctl_client_complete(client, 0, 0);
        umockdev_ioctl_data_unref(d);
        return TRUE;
      }
      case USBDEVFS_GETDRIVER: {
        UMockdevIoctlData* d = resolve(sizeof(usbdevfs_getdriver));
        auto* g = reinterpret_cast<usbdevfs_getdriver*>(d->data);
        if (driver_bound) {
          std::snprintf(g->driver, sizeof g->driver, "usblp");
          umockdev_ioctl_client_complete(client, 0, 0);
        } else {
          umockdev_ioctl_client_complete(client, -1, ENODATA);
        }
        umockdev_ioctl_data_unref(d);
        return TRUE;
      }
      case USBDEVFS_IOCTL: {
        UMockdevIoctlData* d = resolve(sizeof(usbdevfs_ioctl));
        const auto* c = reinterpret_cast<const usbdevfs_ioctl*>(d->data);
        const std::string ifno = std::to_string(c->ifno);
        // The kernel answers a successful CONNECT with a positive value (a driver was bound).
        long result = 0;
        if (static_cast<unsigned long>(c->ioctl_code) == USBDEVFS_DISCONNECT) {
          driver_bound = false;
          events.push_back("detach " + ifno);
        } else if (static_cast<unsigned long>(c->ioctl_code) == USBDEVFS_CONNECT) {
          driver_bound = true;
          events.push_back("attach " + ifno);
          result = 1;
        }
        umockdev_ioctl_client_complete(client, result, 0);
        umockdev_ioctl_data_unref(d);
        return TRUE;
      }
      case USBDEVFS_CLAIMINTERFACE:
      case USBDEVFS_RELEASEINTERFACE: {
        UMockdevIoctlData* d = resolve(sizeof(unsigned int));
        unsigned int ifno = 0;
        std::memcpy(&ifno, d->data, sizeof ifno);
        const bool claim = request == USBDEVFS_CLAIMINTERFACE;
        if (claim && driver_bound) {
          umockdev_ioctl_client_complete(client, -1, EBUSY);
        } else {
          events.push_back((claim ? "claim " : "release ") + std::to_string(ifno));
          umockdev_ioctl_client_complete(client, 0, 0);
        }
        umockdev_ioctl_data_unref(d);
        return TRUE;
      }
      case USBDEVFS_CLEAR_HALT:
        stalled = false;
        events.push_back("clear_halt");
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      case USBDEVFS_SETINTERFACE:
      case USBDEVFS_RESET:
      case USBDEVFS_RESETEP:
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      case USBDEVFS_SUBMITURB: {
        UMockdevIoctlData* urb_data = resolve(sizeof(usbdevfs_urb));
        auto* urb = reinterpret_cast<usbdevfs_urb*>(urb_data->data);
        UMockdevIoctlData* buffer =
            umockdev_ioctl_data_resolve(urb_data, offsetof(usbdevfs_urb, buffer),
                                        static_cast<gsize>(urb->buffer_length), nullptr);
        bool handled = true;
        if (urb->type == USBDEVFS_URB_TYPE_CONTROL && urb->buffer_length >= 8) {
          const auto answer = control(buffer->data);
          const std::size_t room = static_cast<std::size_t>(urb->buffer_length) - 8;
          if (answer) {
            const std::size_t n = std::min(room, answer->size());
            std::memcpy(buffer->data + 8, answer->data(), n);
            urb->actual_length = static_cast<int>(n);
            urb->status = 0;
          } else {
            urb->actual_length = 0;
            urb->status = -EPIPE;
          }
          completed.push_back(umockdev_ioctl_data_ref(urb_data));
        } else if (urb->type == USBDEVFS_URB_TYPE_BULK && urb->endpoint == kBulkOut) {
          submit_bulk_out(urb, buffer->data, urb_data);
        } else {
          handled = false;
        }
        if (handled) {
          umockdev_ioctl_client_complete(client, 0, 0);
        } else {
          umockdev_ioctl_client_complete(client, -1, EINVAL);
        }
        umockdev_ioctl_data_unref(buffer);
        umockdev_ioctl_data_unref(urb_data);
        return TRUE;
      }
      case USBDEVFS_REAPURB:
      case USBDEVFS_REAPURBNDELAY: {
        if (completed.empty()) {
          umockdev_ioctl_client_complete(client, -1, EAGAIN);
          return TRUE;
        }
        UMockdevIoctlData* urb_data = completed.front();
        completed.pop_front();
        UMockdevIoctlData* pointer = resolve(sizeof(void*));
        umockdev_ioctl_data_set_ptr(pointer, 0, urb_data);
        umockdev_ioctl_client_complete(client, 0, 0);
        umockdev_ioctl_data_unref(pointer);
        umockdev_ioctl_data_unref(urb_data);
        return TRUE;
      }
      case USBDEVFS_DISCARDURB: {
        const auto address = reinterpret_cast<gulong>(*reinterpret_cast<void**>(arg->data));
        const auto it = std::find_if(flying.begin(), flying.end(), [&](UMockdevIoctlData* d) {
          return d->client_addr == address;
        });
        if (it == flying.end()) {
          umockdev_ioctl_client_complete(client, -1, EINVAL);
          return TRUE;
        }
        UMockdevIoctlData* urb_data = *it;
        flying.erase(it);
        reinterpret_cast<usbdevfs_urb*>(urb_data->data)->status = -ENOENT;
        completed.push_back(urb_data);
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
      }
      default:
        return FALSE;
    }
  }
};

namespace {

gboolean on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer user_data) {
  return static_cast<MockUsbPrinter::State*>(user_data)->handle(client);
}

}  // namespace

MockUsbPrinter::MockUsbPrinter(MockUsbPrinterSpec spec) : state_(std::make_unique<State>()) {
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload == nullptr || std::strstr(preload, "libumockdev-preload") == nullptr) {
    throw std::runtime_error("not under umockdev (run with umockdev-wrapper)");
  }
  state_->spec = std::move(spec);
  state_->driver_bound = state_->spec.kernel_driver_bound;
  state_->testbed = umockdev_testbed_new();
  state_->handler = umockdev_ioctl_base_new();
  g_signal_connect(state_->handler, "handle-ioctl", G_CALLBACK(on_ioctl), state_.get());
  // The handler must be in place before the node appears, so that an open right after the
  // add already talks to it.
  GError* error = nullptr;
  if (!umockdev_testbed_attach_ioctl(state_->testbed, kDevNode, state_->handler, &error)) {
    const std::string message = error != nullptr ? error->message : "unknown error";
    g_clear_error(&error);
    throw std::runtime_error("umockdev_testbed_attach_ioctl: " + message);
  }
  add_device();
}

MockUsbPrinter::~MockUsbPrinter() {
  umockdev_testbed_detach_ioctl(state_->testbed, kDevNode, nullptr);
  g_clear_object(&state_->handler);
  g_clear_object(&state_->testbed);
}

void MockUsbPrinter::add_device() {
  const auto& s = state_->spec;
  char ids[64];
  std::snprintf(ids, sizeof ids, "A: idVendor=%04x\\n\nA: idProduct=%04x\\n\n", s.vendor_id,
                s.product_id);
  const std::string record = std::string("P: /devices/pci0000:00/usb1/1-1\n") +
                             "N: bus/usb/001/002\n"
                             "E: SUBSYSTEM=usb\n"
                             "E: DEVTYPE=usb_device\n"
                             "E: DRIVER=usb\n"
                             "E: BUSNUM=001\n"
                             "E: DEVNUM=002\n"
                             "E: DEVNAME=" +
                             kDevNode +
                             "\n"
                             "A: busnum=1\\n\n"
                             "A: devnum=2\\n\n"
                             "A: speed=480\\n\n"
                             "A: bConfigurationValue=1\\n\n" +
                             ids + "A: serial=" + s.serial + "\\n\n" +
                             "H: descriptors=" + hex(descriptors(s)) + "\n";
  GError* error = nullptr;
  if (!umockdev_testbed_add_from_string(state_->testbed, record.c_str(), &error)) {
    const std::string message = error != nullptr ? error->message : "unknown error";
    g_clear_error(&error);
    throw std::runtime_error("umockdev_testbed_add_from_string: " + message);
  }
  state_->syspath = "/sys/devices/pci0000:00/usb1/1-1";
  state_->present = true;
}

std::vector<std::uint8_t> MockUsbPrinter::received() const {
  std::lock_guard lock(state_->mutex);
  return state_->received;
}

std::vector<std::string> MockUsbPrinter::events() const {
  std::lock_guard lock(state_->mutex);
  return state_->events;
}

bool MockUsbPrinter::kernel_driver_bound() const {
  std::lock_guard lock(state_->mutex);
  return state_->driver_bound;
}

void MockUsbPrinter::stall_after(std::size_t bytes) {
  std::lock_guard lock(state_->mutex);
  state_->stall_budget = bytes;
}

void MockUsbPrinter::limit_each_write(std::size_t bytes) {
  std::lock_guard lock(state_->mutex);
  state_->write_limit = bytes;
}

void MockUsbPrinter::hang_after(std::size_t bytes) {
  std::lock_guard lock(state_->mutex);
  state_->hang_budget = bytes;
}

void MockUsbPrinter::unplug_after(std::size_t bytes) {
  std::lock_guard lock(state_->mutex);
  state_->unplug_budget = bytes;
}

void MockUsbPrinter::unplug() {
  {
    std::lock_guard lock(state_->mutex);
    state_->unplugged = true;
  }
  if (state_->present) {
    umockdev_testbed_remove_device(state_->testbed, state_->syspath.c_str());
    state_->present = false;
  }
}

void MockUsbPrinter::plug() {
  {
    std::lock_guard lock(state_->mutex);
    state_->unplugged = false;
    state_->stalled = false;
    state_->stall_budget.reset();
    state_->hang_budget.reset();
    state_->unplug_budget.reset();
    state_->driver_bound = state_->spec.kernel_driver_bound;
  }
  if (!state_->present) add_device();
}

void MockUsbPrinter::set_port_status(std::uint8_t status) {
  std::lock_guard lock(state_->mutex);
  state_->port_status = status;
}

}  // namespace countershade::testing
