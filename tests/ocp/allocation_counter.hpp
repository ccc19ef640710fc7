#pragma once
/// \file allocation_counter.hpp
/// The number of global operator new calls of the test program so far: allocation_counter.cpp
/// replaces operator new / delete (in a source of its own: with the replacement visible where
/// new and delete are inlined, GCC warns of a mismatched new / free pair). Link that source
/// into exactly one test binary that needs it.
namespace magmas::test {
long allocation_count();
}  // namespace magmas::test
