"""Rewrites a .vtu with VTK's own writer (vtkXMLUnstructuredGridWriter:
appended raw, zlib in VTK's default 32 KiB blocks, UInt64 headers), the
layout of the files ParaView and VTK users have: bench/big_mesh.sh reads
both versions.   vtk_rewrite.py IN.vtu OUT.vtu"""
import sys

from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader, vtkXMLUnstructuredGridWriter

r = vtkXMLUnstructuredGridReader()
r.SetFileName(sys.argv[1])
r.Update()
w = vtkXMLUnstructuredGridWriter()
w.SetInputData(r.GetOutput())
w.SetFileName(sys.argv[2])
w.SetDataModeToAppended()
w.EncodeAppendedDataOff()
w.SetCompressorTypeToZLib()
w.SetHeaderTypeToUInt64()
if not w.Write():
    sys.exit(f"{sys.argv[2]}: VTK could not write it")
