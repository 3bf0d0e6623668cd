// Colour interpolation between two RGB colours in the colour spaces of
// ParaView's colour maps (issue 14, part 4: the "ColorSpace" of a preset):
// RGB, HSV, CIELAB and Moreland's diverging Msh space. The colours are
// display RGB (sRGB-encoded), as ParaView's presets give them; Lab and Msh
// go through CIE XYZ under D65 with the sRGB transfer curve, the way VTK's
// vtkMath::RGBToLab and vtkColorTransferFunction do (the parse checks the
// result against vtkColorTransferFunction itself:
// ParaViewPresets.ColoursMatchVtkColorTransferFunction).
#pragma once

#include <string>

#include "optivol/core/vec.h"

namespace optivol {

enum class ColorSpace { RGB, HSV, Lab, Diverging };
// "RGB", "HSV", "Lab" (also "CIELAB"), "Diverging"; throws naming `where`.
ColorSpace parse_color_space(const std::string& name, const std::string& where);

struct Rgb64 {
  double r, g, b;
};
// The colour a fraction s in [0, 1] of the way from a to b in `space`
// (HSV as ParaView interpolates it: hue linear in [0, 1], without wrapping
// the short way round).
Rgb64 interpolate_color(ColorSpace space, Rgb64 a, Rgb64 b, double s);

}  // namespace optivol
