// A 128-bit integer for exact edge functions on large screen coordinates.
#pragma once
namespace tetvr::render {
__extension__ typedef __int128 Int128;
}
