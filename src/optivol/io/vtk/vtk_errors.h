// VTK adapter helpers shared by its readers: VTK reports problems as error
// and warning events rather than exceptions; ErrorSink collects the first one
// so that the reader can raise an optivol::Error naming the file.
#pragma once

#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkSmartPointer.h>

#include <fstream>
#include <string>

#include "optivol/error.h"

namespace optivol {

struct VtkErrorSink {
  std::string message;
  vtkSmartPointer<vtkCallbackCommand> cmd = vtkSmartPointer<vtkCallbackCommand>::New();
  VtkErrorSink() {
    cmd->SetClientData(this);
    cmd->SetCallback([](vtkObject*, unsigned long, void* client, void* call) {
      auto* self = static_cast<VtkErrorSink*>(client);
      if (self->message.empty() && call) self->message = static_cast<const char*>(call);
    });
  }
  void watch(vtkObject* o) {
    o->AddObserver(vtkCommand::ErrorEvent, cmd);
    o->AddObserver(vtkCommand::WarningEvent, cmd);
  }
  // Throws naming `path` with the first line of VTK's first message, if any.
  void check(const std::string& path) const {
    if (!message.empty()) fail(path, "VTK: " + message.substr(0, message.find('\n')).substr(0, 300));
  }
};

inline void require_readable(const std::string& path) {
  if (!std::ifstream(path, std::ios::binary)) fail(path, "cannot open");
}

}  // namespace optivol
