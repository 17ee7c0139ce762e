#include "printer/backends/backend.h"

#include "printer/backends/hotfolder_backend.h"
#include "printer/backends/usb_backend.h"

namespace countershade::printer {

std::unique_ptr<Backend> make_backend(const PrinterConfig& printer) {
  if (const auto* folder = std::get_if<HotFolderUri>(&printer.device)) {
    return std::make_unique<HotFolderBackend>(*folder);
  }
  return std::make_unique<UsbBackend>(std::get<UsbUri>(printer.device));
}

}  // namespace countershade::printer
