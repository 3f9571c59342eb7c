#include "pipeline/speech/aligner.h"

#include <pocketsphinx.h>
#include <sphinxbase/fsg_model.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "pipeline/speech/arpabet.h"
#include "pipeline/speech/speech_coverage.h"
#include "pipeline/speech/text_words.h"

namespace articula::speech {

namespace {

constexpr int kRate = 16000;
constexpr int kFrameSamples = 160;  // -frate 100: one frame each 10 ms
constexpr double kFrameS = 0.01;
constexpr int kMinFramesPerPhone = 3;
constexpr double kFastestPhoneS = 0.04;  // the en-us model's phones are 3-state left-to-right HMMs
constexpr const char* kForcedSearch = "forced";
constexpr const char* kPhoneSearch = "phones";

std::string PhoneWord(const std::string& phone) { return "ph_" + phone; }

// A search's segment label as a phone: "ph_AH" (forced) or "AH" (phone
// loop); silence, noise and sentence marks are SIL.
std::string PhoneOf(const char* word) {
  std::string w = word ? word : "";
  if (w.rfind("ph_", 0) == 0) w = w.substr(3);
  return IsArpabetPhone(w) ? w : std::string(kSilence);
}

double SecondsOf(size_t samples) { return static_cast<double>(samples) / kRate; }

// The forced search's segments read back as words: the pronunciation of
// each of words[begin, ...) in turn (backtracking over alternatives that
// begin alike). Returns the planned word of each segment (-1 silence) and
// how many words were placed whole.
struct Parse {
  std::vector<int> word_of_segment;
  size_t words = 0;
  size_t phones_used = 0;
};

Parse ParseSegments(const std::vector<Aligner::Segment>& segs, const std::vector<PlannedWord>& words, size_t begin,
                    size_t end) {
  std::vector<size_t> phone_seg;  // non-silence segments
  for (size_t i = 0; i < segs.size(); ++i)
    if (segs[i].label != kSilence) phone_seg.push_back(i);
  std::vector<int> choice, best_choice;  // the word each phone belongs to
  size_t best_words = 0;
  std::vector<std::vector<bool>> dead(end - begin + 1, std::vector<bool>(phone_seg.size() + 1, false));
  const std::function<bool(size_t, size_t)> walk = [&](size_t w, size_t p) -> bool {
    if (w - begin > best_words || best_choice.empty()) {
      best_words = w - begin;
      best_choice = choice;
    }
    if (p == phone_seg.size()) return w == end;
    if (w == end || dead[w - begin][p]) return false;
    for (const Pronunciation& pron : words[w].pronunciations) {
      if (p + pron.size() > phone_seg.size()) continue;
      bool same = true;
      for (size_t k = 0; k < pron.size() && same; ++k) same = segs[phone_seg[p + k]].label == pron[k];
      if (!same) continue;
      choice.insert(choice.end(), pron.size(), static_cast<int>(w));
      if (walk(w + 1, p + pron.size())) return true;
      choice.resize(choice.size() - pron.size());
    }
    dead[w - begin][p] = true;
    return false;
  };
  const bool whole = walk(begin, 0);
  Parse out;
  if (whole) {
    best_choice = choice;
    best_words = end - begin;
  }
  out.words = best_words;
  out.phones_used = best_choice.size();
  out.word_of_segment.assign(segs.size(), -1);
  for (size_t k = 0; k < best_choice.size(); ++k) out.word_of_segment[phone_seg[k]] = best_choice[k];
  return out;
}

// Appends a phone, merging a silence into the silence before it.
void AppendPhone(Alignment* a, AlignedPhone p) {
  if (p.end_s <= p.start_s) return;
  if (!a->phones.empty() && p.phone == kSilence && a->phones.back().phone == kSilence) {
    a->phones.back().end_s = p.end_s;
    return;
  }
  a->phones.push_back(std::move(p));
}

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", s);
  return buf;
}

}  // namespace

Expected<std::unique_ptr<Aligner>> Aligner::Create(const AlignerOptions& options) {
  namespace fs = std::filesystem;
  const std::string hmm = options.model_dir + "/en-us";
  const std::string phone_lm = options.model_dir + "/en-us-phone.lm.bin";
  for (const std::string& need : {hmm + "/mdef", hmm + "/means", phone_lm})
    if (!fs::exists(need))
      return Status::Error(need + ": PocketSphinx en-us model file missing (Debian's pocketsphinx-en-us installs it)");
  auto lexicon = Lexicon::Load(options.dictionary.empty() ? options.model_dir + "/cmudict-en-us.dict" : options.dictionary);
  if (!lexicon) return lexicon.status();
  std::unique_ptr<Aligner> a(new Aligner(options, std::move(*lexicon)));
  // The decoder's own dictionary holds only the 39 phones as words (the
  // grammar is over phones), so it loads in milliseconds; fillers (<sil>)
  // come from the model's noisedict.
  // -remove_silence no: the default voice-activity detector drops silent
  // frames, which would shift every later time. -topn 16: 16 of each
  // codebook's 128 Gaussians per frame (default 4) put 1.5 % more of the
  // Festival boundaries within 30 ms (docs/SPEECH.md). -allphone_ci: the
  // phonetic mode decodes context-independent phones, 0.05x real time
  // instead of 6x.
  std::vector<std::string> args = {"-hmm", hmm, "-dict", "/dev/null", "-logfn", "/dev/null", "-bestpath", "no",
                                   "-fsgusefiller", "no", "-remove_silence", "no", "-topn", "16", "-allphone_ci", "yes"};
  std::vector<char*> argv;
  for (std::string& x : args) argv.push_back(x.data());
  cmd_ln_t* config = cmd_ln_parse_r(nullptr, ps_args(), static_cast<int32>(argv.size()), argv.data(), TRUE);
  if (config == nullptr) return Status::Error("pocketsphinx: cannot build its configuration");
  a->ps_ = ps_init(config);
  cmd_ln_free_r(config);
  if (a->ps_ == nullptr) return Status::Error(hmm + ": PocketSphinx cannot load this acoustic model");
  for (const char* phone : kArpabetPhones)
    if (ps_add_word(a->ps_, PhoneWord(phone).c_str(), phone, FALSE) < 0)
      return Status::Error(std::string("pocketsphinx: the model has no phone ") + phone);
  if (ps_set_allphone_file(a->ps_, kPhoneSearch, phone_lm.c_str()) != 0)
    return Status::Error(phone_lm + ": PocketSphinx cannot load this phone language model");
  return a;
}

Aligner::~Aligner() {
  if (ps_ != nullptr) ps_free(ps_);
}

Status Aligner::SetGrammar(const std::vector<PlannedWord>& words, size_t begin, size_t end, bool open_end) {
  int states = 1;
  for (size_t w = begin; w < end; ++w) {
    states += 1;
    for (const Pronunciation& p : words[w].pronunciations) states += static_cast<int>(p.size()) - 1;
  }
  logmath_t* lmath = ps_get_logmath(ps_);
  fsg_model_t* fsg = fsg_model_init(kForcedSearch, lmath, 1.0f, states);
  int next_state = 1, boundary = 0;
  std::vector<int> boundaries = {0};
  for (size_t w = begin; w < end; ++w) {
    const int to = next_state++;
    const int32 logp = logmath_log(lmath, 1.0 / static_cast<double>(words[w].pronunciations.size()));
    for (const Pronunciation& p : words[w].pronunciations) {
      int from = boundary;
      for (size_t k = 0; k < p.size(); ++k) {
        const int wid = fsg_model_word_add(fsg, PhoneWord(p[k]).c_str());
        const int dest = k + 1 == p.size() ? to : next_state++;
        fsg_model_trans_add(fsg, from, dest, k == 0 ? logp : 0, wid);
        from = dest;
      }
    }
    boundary = to;
    boundaries.push_back(to);
  }
  fsg->start_state = 0;
  fsg->final_state = boundary;
  // Silence at every word boundary; at the grammar's end only when it is the
  // text's end (a trailing pause). A window's grammar that stops short of
  // the text ends in speech: a silence loop there would only cost time.
  const bool text_ends_here = end == words.size();
  for (int b : boundaries)
    if (!open_end || b != boundary || text_ends_here) fsg_model_add_silence(fsg, "<sil>", b, options_.silence_probability);
  // An open end: the audio may stop anywhere in the text, even inside a
  // word (a window's cut, a recording stopped mid-sentence), so every state
  // after the first phone leads on to the end.
  if (open_end)
    for (int st = 1; st < states; ++st)
      if (st != boundary) fsg_model_null_trans_add(fsg, st, boundary, 0);
  const int rc = ps_set_fsg(ps_, kForcedSearch, fsg);
  fsg_model_free(fsg);  // the search keeps its own reference
  if (rc != 0) return Status::Error("pocketsphinx: cannot build the alignment grammar");
  return Status::Ok();
}

Expected<std::vector<Aligner::Segment>> Aligner::Decode(std::span<const int16_t> audio, const char* search) {
  if (ps_set_search(ps_, search) != 0) return Status::Error(std::string("pocketsphinx: no search ") + search);
  // A new stream for each window: segment frames count from its start.
  if (ps_start_stream(ps_) < 0 || ps_start_utt(ps_) < 0) return Status::Error("pocketsphinx: cannot start an utterance");
  if (ps_process_raw(ps_, audio.data(), audio.size(), FALSE, TRUE) < 0) {
    ps_end_utt(ps_);
    return Status::Error("pocketsphinx: cannot process the audio");
  }
  if (ps_end_utt(ps_) < 0) return Status::Error("pocketsphinx: cannot finish the utterance");
  std::vector<Segment> segs;
  for (ps_seg_t* it = ps_seg_iter(ps_); it != nullptr; it = ps_seg_next(it)) {
    Segment s;
    ps_seg_frames(it, &s.first_frame, &s.last_frame);
    int32 ascr = 0, lscr = 0, lback = 0;
    ps_seg_prob(it, &ascr, &lscr, &lback);
    s.ascr = ascr;
    s.label = PhoneOf(ps_seg_word(it));
    if (s.last_frame >= s.first_frame) segs.push_back(std::move(s));
  }
  return segs;
}

Expected<Alignment> Aligner::Align(std::span<const int16_t> audio, std::string_view text, Alignment* partial,
                                   TextEnd text_end) {
  auto words = SplitWords(text);
  if (!words) return words.status();
  auto planned = PronounceWords(lexicon_, *words);
  if (!planned) return planned.status();
  return Align(audio, *planned, partial, text_end);
}

Expected<Alignment> Aligner::Align(std::span<const int16_t> audio, const std::vector<PlannedWord>& words,
                                   Alignment* partial, TextEnd text_end) {
  const bool may_run_past = text_end == TextEnd::kMayRunPastAudio;
  if (words.empty()) return Status::Error("text: empty (no words to align)");
  size_t min_phones = 0;
  for (const PlannedWord& w : words) min_phones += w.min_phones();
  const double duration = SecondsOf(audio.size());
  const double min_duration = static_cast<double>(min_phones * kMinFramesPerPhone) * kFrameS;
  if (audio.size() < static_cast<size_t>(kMinFramesPerPhone * kFrameSamples))
    return Status::Error("audio is " + Seconds(duration) + " long, too short for any word (30 ms a phone)");
  if (duration < min_duration && !may_run_past)
    return Status::Error("audio is " + Seconds(duration) + " long, shorter than its text can be spoken in: " +
                         std::to_string(words.size()) + " words, " + std::to_string(min_phones) + " phones, take at least " +
                         Seconds(min_duration) + " (30 ms a phone)");

  Alignment out;
  out.duration_s = duration;
  const size_t piece = static_cast<size_t>(options_.max_piece_s * kRate);
  const int guard_frames = static_cast<int>(options_.piece_guard_s / kFrameS);
  size_t next_word = 0, pos = 0;
  int current_word = -1;  // the planned word the last phone belongs to
  Status failure = Status::Ok();
  while (next_word < words.size()) {
    const size_t remaining = audio.size() - pos;
    const bool last = remaining <= piece + piece / 2;
    const size_t len = last ? remaining : piece;
    // The words that could be spoken in this window, at most: at 25 phones
    // a second, faster than anyone speaks for long (conversational English
    // runs at 10-15).
    size_t end_word = next_word;
    double least_s = 0;
    while (end_word < words.size() && (last || least_s <= SecondsOf(len))) {
      least_s += static_cast<double>(words[end_word].min_phones()) * kFastestPhoneS;
      ++end_word;
    }
    if (Status s = SetGrammar(words, next_word, end_word, !last || may_run_past); !s) return s;
    auto forced = Decode(audio.subspan(pos, len), kForcedSearch);
    if (!forced) return forced.status();
    const Parse parse = ParseSegments(*forced, words, next_word, end_word);
    const int window_frames = static_cast<int>(len / kFrameSamples);
    // The words kept: all of the last window's; else those that end clear
    // of the window's end (the next window aligns them again).
    size_t keep = parse.words;
    int keep_until = -1;  // last frame kept
    if (!last) {
      keep = 0;
      for (size_t i = 0; i < forced->size(); ++i) {
        const int w = parse.word_of_segment[i];
        if (w < 0) continue;
        const bool word_ends = i + 1 == forced->size() || parse.word_of_segment[i + 1] != w;
        if (word_ends && (*forced)[i].last_frame < window_frames - guard_frames) {
          keep = static_cast<size_t>(w) - next_word + 1;
          keep_until = (*forced)[i].last_frame;
        }
      }
    }
    if (keep == 0) {
      failure = Status::Error("the text does not match the audio: no word from '" + words[next_word].word.text +
                              "' (word " + std::to_string(next_word + 1) + ") on could be placed after " +
                              Seconds(SecondsOf(pos)));
      break;
    }
    const double t0 = SecondsOf(pos);
    const double window_end = t0 + SecondsOf(len);
    for (size_t i = 0; i < forced->size(); ++i) {
      const Segment& g = (*forced)[i];
      const int w = parse.word_of_segment[i];
      if (w >= 0 && static_cast<size_t>(w) >= next_word + keep) break;
      if (keep_until >= 0 && g.first_frame > keep_until) break;
      AlignedPhone p;
      p.phone = w < 0 ? kSilence : g.label;
      p.start_s = t0 + g.first_frame * kFrameS;
      p.end_s = std::min(window_end, t0 + (g.last_frame + 1) * kFrameS);
      if (!out.phones.empty()) p.start_s = out.phones.back().end_s;  // contiguous across windows
      const double fit = g.ascr;
      if (w >= 0) {
        if (w != current_word) {
          current_word = w;
          AlignedWord aw;
          aw.text = words[w].word.text;
          aw.source = ToString(words[w].source);
          aw.start_s = p.start_s;
          aw.first_phone = static_cast<int>(out.phones.size());
          out.words.push_back(aw);
        }
        AlignedWord& aw = out.words.back();
        aw.end_s = p.end_s;
        aw.phone_count += 1;
        aw.fit_per_frame += fit;  // a sum until divided below
        p.word = static_cast<int>(out.words.size()) - 1;
        out.phones.push_back(std::move(p));
      } else {
        AppendPhone(&out, std::move(p));
      }
    }
    next_word += keep;
    if (last) {
      if (parse.words < end_word - next_word + keep && !may_run_past) {
        failure = Status::Error("the text does not match the audio: the alignment ends at word " +
                                std::to_string(next_word) + " of " + std::to_string(words.size()) + "; '" +
                                words[next_word].word.text + "' and what follows were not found");
      }
      pos = audio.size();
      break;
    }
    pos += static_cast<size_t>(keep_until + 1) * kFrameSamples;
  }
  // The phones cover the recording: silence to its end.
  const double covered = out.phones.empty() ? 0 : out.phones.back().end_s;
  if (covered < duration) AppendPhone(&out, {kSilence, covered, duration, -1});
  if (!out.phones.empty()) out.phones.front().start_s = 0;

  for (AlignedWord& w : out.words) {
    const AlignedPhone& last_phone = out.phones[w.first_phone + w.phone_count - 1];
    const double frames = std::max(1.0, std::round((last_phone.end_s - out.phones[w.first_phone].start_s) / kFrameS));
    w.fit_per_frame /= frames;
    w.matched = w.fit_per_frame >= options_.min_fit_per_frame;
  }
  // Loudness: speech the text has no words for, words that were not said.
  const Coverage coverage = CheckCoverage(out, audio);
  for (int w : coverage.silent_words) out.words[static_cast<size_t>(w)].matched = false;
  const double last_word_end = out.words.empty() ? 0 : out.words.back().end_s;
  for (const auto& [from, to] : coverage.speech_in_silence) {
    if (may_run_past && from >= last_word_end) continue;  // the words cut off by the recording's end
    if (failure.ok())
      failure = Status::Error("the text does not match the audio: speech at " + Seconds(from) + " to " + Seconds(to) +
                              " is in no word of the text");
  }
  size_t unmatched = 0;
  for (const AlignedWord& w : out.words) unmatched += w.matched ? 0 : 1;
  for (size_t i = out.words.size(); i < words.size(); ++i) out.unaligned_words.push_back(words[i].word.text);
  if (failure.ok() && static_cast<double>(unmatched) > options_.max_unmatched_fraction * static_cast<double>(words.size())) {
    std::string which;
    for (const AlignedWord& w : out.words)
      if (!w.matched && which.size() < 60) which += (which.empty() ? "'" : ", '") + w.text + "'";
    failure = Status::Error("the text does not match the audio: " + std::to_string(unmatched) + " of " +
                            std::to_string(words.size()) + " words do not sound as written (" + which + ")");
  }
  if (!failure.ok()) {
    if (partial != nullptr) *partial = out;
    return failure;
  }
  return out;
}

Expected<Alignment> Aligner::RecognizePhones(std::span<const int16_t> audio) {
  if (audio.empty()) return Status::Error("audio: no samples");
  Alignment out;
  out.from_text = false;
  out.duration_s = SecondsOf(audio.size());
  const size_t piece = static_cast<size_t>(options_.max_piece_s * kRate);
  for (size_t pos = 0; pos < audio.size(); pos += piece) {
    const size_t len = std::min(piece, audio.size() - pos);
    auto segs = Decode(audio.subspan(pos, len), kPhoneSearch);
    if (!segs) return segs.status();
    const double t0 = SecondsOf(pos), t1 = SecondsOf(pos + len);
    for (const Segment& g : *segs) {
      const double start = out.phones.empty() ? 0 : out.phones.back().end_s;
      AppendPhone(&out, {g.label, start, std::min(t1, t0 + (g.last_frame + 1) * kFrameS), -1});
    }
  }
  const double covered = out.phones.empty() ? 0 : out.phones.back().end_s;
  if (covered < out.duration_s) AppendPhone(&out, {kSilence, covered, out.duration_s, -1});
  return out;
}

}  // namespace articula::speech
