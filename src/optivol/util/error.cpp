#include "optivol/error.h"

namespace optivol {

void fail(const std::string& file, const std::string& message) {
  if (file.empty()) throw Error(message);
  throw Error(file + ": " + message);
}

}  // namespace optivol
