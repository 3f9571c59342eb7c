// What the aligner finds in a recording: when each word and each phone was
// spoken, on a 10 ms grid (PocketSphinx's frame rate). The phone tier covers
// the recording without gaps; "SIL" fills silences and pauses.
#pragma once

#include <string>
#include <vector>

namespace articula::speech {

struct AlignedPhone {
  std::string phone;  // ARPAbet, or "SIL"
  double start_s = 0, end_s = 0;
  int word = -1;      // index into Alignment::words, -1 for silence
};

struct AlignedWord {
  std::string text;  // as written in the text
  double start_s = 0, end_s = 0;
  int first_phone = 0, phone_count = 0;  // into Alignment::phones
  std::string source;  // where its phones came from: "dictionary", "espeak-ng", ...
  // Acoustic fit: the forced path's log-likelihood per 10 ms frame relative
  // to each frame's best-scoring active state (PocketSphinx's score units;
  // <= 0, and lower where the audio does not sound like the word).
  double fit_per_frame = 0;
  bool matched = true;  // false: the audio here does not sound like the word
};

struct Alignment {
  std::vector<AlignedWord> words;
  std::vector<AlignedPhone> phones;
  double duration_s = 0;
  // false for phone recognition without text (PocketSphinx's phonetic
  // mode): there are no words, and the phones are a less reliable guess.
  bool from_text = true;
  // Words of the text that were not placed (a failed alignment's partial
  // result), in text order.
  std::vector<std::string> unaligned_words;

  // The phone at time t (the last one at or after the end), nullptr when
  // there are no phones.
  const AlignedPhone* PhoneAt(double t_s) const;
};

}  // namespace articula::speech
