// Decoding and checking of the render options the renderers share.
#pragma once

#include <initializer_list>
#include <string>
#include <utility>

#include "optivol/error.h"
#include "optivol/render.h"

namespace optivol {

class TransferFunction;

// The enum value named `value` among `choices`; an error naming `key` otherwise.
template <class E>
E pick(const std::string& value, const char* key, std::initializer_list<std::pair<const char*, E>> choices) {
  std::string names;
  for (const auto& [name, e] : choices) {
    if (value == name) return e;
    names += (names.empty() ? "" : " or ") + std::string(name);
  }
  fail(key, "unknown " + std::string(key) + " '" + value + "' (expected " + names + ")");
}

// Image size, early-termination threshold, step, background and threads:
// the checks every renderer makes; throws naming the option.
void check_common_options(const RenderOptions& o);
// The emission estimator's schemes composite a grey tau: a TF with per-channel
// tau is refused (Error naming the TF), not silently reduced to its maximum.
void check_grey_extinction(const TransferFunction& tf);

}  // namespace optivol
