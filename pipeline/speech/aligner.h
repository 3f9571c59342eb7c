// Phone-level forced alignment of speech to its text with PocketSphinx
// (Debian's libpocketsphinx, 0.8 "5prealpha", and its en-us continuous
// model), through its public API only.
//
// The text's words become a finite-state grammar over phones: a state
// between every two words with an optional, repeatable silence on it, and
// from each state one chain of phone "words" per pronunciation of the next
// word (dictionary, else espeak-ng). PocketSphinx's FSG search then finds
// the best path with cross-word triphones, and its segments are the phones
// at 10 ms frames. Without text, its phonetic mode (-allphone, the en-us
// phone language model) recognises phones.
//
// Each word's fit is its acoustic log-likelihood per frame on the forced
// path, in PocketSphinx's score units, relative to the best-scoring active
// state of each frame. Words that fit far worse than speech matching its
// text does are unmatched, and a text that mostly does not match the audio
// (or whose grammar the decoder cannot finish) fails, with the partial
// result. Audio longer than a piece is aligned window by window, so the
// decoder's memory does not grow with the recording.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "pipeline/core/status.h"
#include "pipeline/speech/alignment.h"
#include "pipeline/speech/lexicon.h"
#include "pipeline/speech/pronouncer.h"

struct ps_decoder_s;

namespace articula::speech {

struct AlignerOptions {
  // Holds en-us/ (the acoustic model), cmudict-en-us.dict and
  // en-us-phone.lm.bin, as Debian's pocketsphinx-en-us installs them.
  std::string model_dir = "/usr/share/pocketsphinx/model/en-us";
  std::string dictionary;  // empty: model_dir/cmudict-en-us.dict
  // Probability of a silence at each word boundary (and at both ends).
  float silence_probability = 0.1f;
  // Audio longer than this is aligned in windows of this length; the words
  // ending within piece_guard_s of a window's end wait for the next one.
  double max_piece_s = 30;
  double piece_guard_s = 4;
  // A word is unmatched when its fit_per_frame is below this. Measured
  // (docs/SPEECH.md): words of correct texts -8 to -43 (1 % below -40),
  // words of wrong texts a median of -45.
  double min_fit_per_frame = -40;
  // The alignment fails when more than this fraction of the words is unmatched.
  double max_unmatched_fraction = 0.3;
};

// Whether all of the text must be in the audio, or the audio may stop
// before the text does (a recording cut mid-sentence): then the words
// spoken are aligned and the rest listed in Alignment::unaligned_words.
enum class TextEnd { kInAudio, kMayRunPastAudio };

class Aligner {
 public:
  // Fails, naming the file, when the model or dictionary is missing.
  static Expected<std::unique_ptr<Aligner>> Create(const AlignerOptions& options = AlignerOptions());
  ~Aligner();
  Aligner(const Aligner&) = delete;
  Aligner& operator=(const Aligner&) = delete;

  // Aligns 16 kHz mono audio (speech::ToMono) to its text. Fails on text
  // without words or with unknown characters, on audio too short for the
  // text (every phone lasts at least 3 frames, 30 ms), and when the text
  // does not match the audio; then `partial` (if given) gets the best
  // partial result: the words placed, unmatched ones marked, and the rest
  // in unaligned_words.
  Expected<Alignment> Align(std::span<const int16_t> audio, std::string_view text, Alignment* partial = nullptr,
                            TextEnd text_end = TextEnd::kInAudio);
  Expected<Alignment> Align(std::span<const int16_t> audio, const std::vector<PlannedWord>& words,
                            Alignment* partial = nullptr, TextEnd text_end = TextEnd::kInAudio);

  // Phone recognition without text; Alignment::from_text is false.
  Expected<Alignment> RecognizePhones(std::span<const int16_t> audio);

  const Lexicon& lexicon() const { return lexicon_; }
  const AlignerOptions& options() const { return options_; }

  struct Segment {
    std::string label;  // ARPAbet phone or "SIL"
    int first_frame = 0, last_frame = 0;  // inclusive
    double ascr = 0;    // acoustic log-likelihood
  };

 private:
  Aligner(AlignerOptions options, Lexicon lexicon) : options_(std::move(options)), lexicon_(std::move(lexicon)) {}
  Expected<std::vector<Segment>> Decode(std::span<const int16_t> audio, const char* search);
  Status SetGrammar(const std::vector<PlannedWord>& words, size_t begin, size_t end, bool open_end);

  AlignerOptions options_;
  Lexicon lexicon_;
  ps_decoder_s* ps_ = nullptr;
};

}  // namespace articula::speech
