#include "esam/version.h"

namespace esam {

const char* library_version() { return ESAM_VK_VERSION_STRING; }

}  // namespace esam
