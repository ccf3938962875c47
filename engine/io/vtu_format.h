// SPDX-License-Identifier: Apache-2.0
// VTK XML UnstructuredGrid .vtu: ascii, base64 binary, zlib-compressed and appended data, UInt32
// and UInt64 headers, either byte order; point- and cell-data arrays as scalar fields.
// Parse* never throws: every problem comes back as a Status naming `name` and the line
// or byte offset. The result still goes through FinishMesh.
//
// Details of ParseVtu:
// - Binary data: base64 inline ("binary") or in <AppendedData> (encoding raw or base64),
//   each array prefixed by a UInt32/UInt64 size header, or with compressor=
//   "vtkZLibDataCompressor" by the block header (nblocks, blocksize, lastblocksize, sizes)
//   and zlib blocks. A base64 header may be encoded on its own or with the data. Other
//   compressors (LZ4, LZMA) are refused. Every size is checked against the data before use.
// - Several Pieces are concatenated (indices offset). One-component numeric PointData
//   and CellData arrays present in every Piece become float ScalarFields (RawMesh::fields,
//   cell_fields: the values of the volume cells only); the others are skipped with a note.
// - Cells: as the legacy reader (10 and 24 to RawMesh::tets in file order, 24 as its corners
//   with a note; other volume cells counted; 0-2D cells counted as ignored_elements).
// Cost: pugixml parses the XML part (raw appended data is never given to it); binary arrays
// are decoded one at a time.
#pragma once

#include <string>
#include <string_view>

#include "engine/mesh/raw_mesh.h"
#include "engine/util/status.h"

namespace xmpvo {

Result<RawMesh> ParseVtu(std::string_view bytes, const std::string& name);
// Refuses a file whose first bytes (after a byte-order mark and whitespace) are not XML.
Status CheckVtuHead(std::string_view head, const std::string& name);

}  // namespace xmpvo
