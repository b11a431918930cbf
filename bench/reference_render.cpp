// The tests' float64 reference integrator as a program, for the VTK comparison
// harness: tetvr_reference_render MESH FIELD CAMERA.json TF.json WxH OUT.npy
#include <iostream>

#include "reference/reference_integrator.hpp"

using namespace tetvr;

int main(int argc, char** argv) {
  if (argc != 7) {
    std::cerr << "usage: " << argv[0] << " MESH FIELD CAMERA.json TF.json WxH OUT.npy\n";
    return 2;
  }
  try {
    TetMesh m = loadTetMesh(argv[1], {argv[2], false});
    Camera cam = loadCamera(argv[3]);
    TransferFunction tf = loadTransferFunction(argv[4]);
    int W = 0, H = 0;
    if (std::sscanf(argv[5], "%dx%d", &W, &H) != 2) throw InputError("size must be WxH");
    writeNpy(argv[6], test::referenceRender(m, cam, tf, W, H));
  } catch (const std::exception& e) {
    std::cerr << "tetvr_reference: " << e.what() << "\n";
    return 1;
  }
}
