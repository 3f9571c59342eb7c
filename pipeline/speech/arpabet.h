// The phone set of speech alignment: the 39 ARPAbet phones of CMUdict and
// PocketSphinx's en-us model (stress marks dropped), plus silence "SIL".
// Festival's radio phone set (what the virtual rig's speech is timed in)
// maps onto it.
#pragma once

#include <array>
#include <string>
#include <string_view>

namespace articula::speech {

inline constexpr std::array<const char*, 39> kArpabetPhones = {
    "AA", "AE", "AH", "AO", "AW", "AY", "B",  "CH", "D",  "DH", "EH", "ER", "EY", "F",  "G",  "HH", "IH", "IY", "JH", "K",
    "L",  "M",  "N",  "NG", "OW", "OY", "P",  "R",  "S",  "SH", "T",  "TH", "UH", "UW", "V",  "W",  "Y",  "Z",  "ZH"};
inline constexpr const char* kSilence = "SIL";

// True for the 39 phones (upper case, no stress digit).
bool IsArpabetPhone(std::string_view phone);

// "AH0" -> "AH"; "ah" -> "AH". Returns "" for anything that is not one of
// the 39 phones once the stress digit is dropped.
std::string NormalizeArpabet(std::string_view phone);

// Festival's radio phones (lower case: pau, dh, ax, axr, ...) as ARPAbet:
// "pau" and "h#" are SIL; ax -> AH, axr -> ER, ix -> IH, dx -> T, el -> L,
// em -> M, en -> N, nx -> N. Returns "" for a name it does not know.
std::string FestivalToArpabet(std::string_view phone);

}  // namespace articula::speech
