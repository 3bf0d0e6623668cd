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

// Runs VTK's reader `Reader` on `path`: readable, one the reader takes (`kind`
// names it in the error), configure(reader) before the update (options,
// array selections), VTK's first message an Error. `sink` watches the
// reader and must outlive it.
template <class Reader, class Configure>
vtkSmartPointer<Reader> run_reader(const std::string& path, const char* kind, VtkErrorSink& sink,
                                   Configure&& configure) {
  require_readable(path);
  auto r = vtkSmartPointer<Reader>::New();
  sink.watch(r);
  if (!r->CanReadFile(path.c_str())) fail(path, std::string("not a ") + kind + " file");
  r->SetFileName(path.c_str());
  configure(r.Get());
  r->Update();
  sink.check(path);
  return r;
}
template <class Reader>
vtkSmartPointer<Reader> run_reader(const std::string& path, const char* kind, VtkErrorSink& sink) {
  return run_reader<Reader>(path, kind, sink, [](Reader*) {});
}

}  // namespace optivol
