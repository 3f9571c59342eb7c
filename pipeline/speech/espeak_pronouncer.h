// Pronunciations for words the dictionary does not have (names, coinages,
// numbers), from espeak-ng's English letter-to-sound rules through its
// library (libespeak-ng, voice en-us). espeak-ng gives IPA; IpaToArpabet
// maps it onto the 39 ARPAbet phones of the acoustic model by longest match
// over a table written for espeak-ng's en-us output (stress and length
// marks and syllable breaks dropped; the flap "ɾ" becomes T, as CMUdict
// spells "butter"). espeak-ng keeps global state, so calls are serialised.
#pragma once

#include <string>
#include <string_view>

#include "pipeline/core/status.h"
#include "pipeline/speech/lexicon.h"

namespace articula::speech {

// ARPAbet for espeak-ng's IPA. Fails, naming the symbol, on IPA the table
// does not cover, and on IPA with no phones.
Expected<Pronunciation> IpaToArpabet(std::string_view ipa);

// espeak-ng's pronunciation of one word (letters, digits, apostrophes,
// hyphens). Fails, naming the word, when espeak-ng cannot be initialised
// or gives nothing the table maps.
Expected<Pronunciation> EspeakPronounce(std::string_view word);

}  // namespace articula::speech
