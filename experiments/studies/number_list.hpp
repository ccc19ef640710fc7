#pragma once
/// \file number_list.hpp
/// "v1,v2,..." lists of numbers as users type them (flags, frequency sets): each item a
/// finite number, blanks around items ignored.
#include <string>
#include <vector>

namespace magmas::studies {

/// "v1,v2,..." -> numbers; throws InputError naming `flag` and the bad item.
std::vector<double> parse_number_list(const std::string& flag, const std::string& text);

}  // namespace magmas::studies
