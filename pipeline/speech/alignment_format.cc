#include "pipeline/speech/alignment_format.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "pipeline/core/json_string.h"
#include "pipeline/io/atomic_file.h"
#include "pipeline/speech/arpabet.h"

namespace articula::speech {

namespace {

// Seconds with up to 6 decimals and no trailing zeros (Praat and JSON
// readers take any decimal).
std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

struct Interval {
  double start, end;
  std::string text;
};

// A tier covering [0, duration]: the gaps between `labelled` intervals are
// empty intervals.
std::vector<Interval> Cover(const std::vector<Interval>& labelled, double duration) {
  std::vector<Interval> out;
  double t = 0;
  for (const Interval& i : labelled) {
    const double start = std::max(t, i.start);
    if (start > t) out.push_back({t, start, ""});
    if (i.end > start) out.push_back({start, i.end, i.text});
    t = std::max(t, i.end);
  }
  if (duration > t || out.empty()) out.push_back({t, std::max(duration, t), ""});
  return out;
}

std::vector<Interval> WordIntervals(const Alignment& a) {
  std::vector<Interval> w;
  for (const AlignedWord& x : a.words) w.push_back({x.start_s, x.end_s, x.text});
  return w;
}

std::vector<Interval> PhoneIntervals(const Alignment& a) {
  std::vector<Interval> p;
  for (const AlignedPhone& x : a.phones) p.push_back({x.start_s, x.end_s, x.phone});
  return p;
}

// Neighbouring phones of one class make one viseme interval.
std::vector<Interval> VisemeIntervals(const Alignment& a, const VisemeTable& table) {
  std::vector<Interval> v;
  for (const AlignedPhone& x : a.phones) {
    const int c = table.ClassOf(x.phone);
    const std::string name = c >= 0 ? table.ClassName(c) : "";
    if (!v.empty() && v.back().text == name && v.back().end == x.start_s)
      v.back().end = x.end_s;
    else
      v.push_back({x.start_s, x.end_s, name});
  }
  return v;
}

std::string PraatString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Viseme(const VisemeTable* table, const std::string& phone) {
  if (table == nullptr) return "";
  const int c = table->ClassOf(phone);
  return c >= 0 ? table->ClassName(c) : "";
}

}  // namespace

std::string AlignmentFormatOf(const std::string& path) {
  for (const char* ext : {".TextGrid", ".json", ".tsv"}) {
    const std::string e = ext;
    if (path.size() > e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0) return e;
  }
  return "";
}

std::string ToTextGrid(const AlignmentDocument& doc) {
  const Alignment& a = *doc.alignment;
  std::vector<std::pair<std::string, std::vector<Interval>>> tiers;
  if (a.from_text) tiers.emplace_back("words", Cover(WordIntervals(a), a.duration_s));
  tiers.emplace_back("phones", Cover(PhoneIntervals(a), a.duration_s));
  if (doc.visemes != nullptr) tiers.emplace_back("visemes", Cover(VisemeIntervals(a, *doc.visemes), a.duration_s));
  if (doc.reference != nullptr) {
    std::vector<Interval> ref;
    for (const Phone& p : *doc.reference) ref.push_back({p.start_s, std::min(p.end_s, a.duration_s), p.name});
    tiers.emplace_back("reference", Cover(ref, a.duration_s));
  }
  std::ostringstream o;
  o << "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n"
    << "xmin = 0\nxmax = " << Num(a.duration_s) << "\ntiers? <exists>\nsize = " << tiers.size() << "\nitem []:\n";
  for (size_t t = 0; t < tiers.size(); ++t) {
    const auto& [name, intervals] = tiers[t];
    o << "    item [" << t + 1 << "]:\n"
      << "        class = \"IntervalTier\"\n"
      << "        name = " << PraatString(name) << "\n"
      << "        xmin = 0\n        xmax = " << Num(a.duration_s) << "\n"
      << "        intervals: size = " << intervals.size() << "\n";
    for (size_t i = 0; i < intervals.size(); ++i)
      o << "        intervals [" << i + 1 << "]:\n"
        << "            xmin = " << Num(intervals[i].start) << "\n"
        << "            xmax = " << Num(intervals[i].end) << "\n"
        << "            text = " << PraatString(intervals[i].text) << "\n";
  }
  return o.str();
}

std::string ToJson(const AlignmentDocument& doc) {
  const Alignment& a = *doc.alignment;
  std::ostringstream o;
  o << "{\n  \"source\": " << JsonString(doc.source) << ",\n  \"duration_s\": " << Num(a.duration_s)
    << ",\n  \"from_text\": " << (a.from_text ? "true" : "false") << ",\n  \"complete\": "
    << (doc.complete ? "true" : "false");
  if (!doc.problem.empty()) o << ",\n  \"problem\": " << JsonString(doc.problem);
  if (doc.visemes != nullptr) {
    o << ",\n  \"visemes\": " << JsonString(doc.visemes->name()) << ",\n  \"viseme_classes\": [";
    for (size_t i = 0; i < doc.visemes->classes().size(); ++i) o << (i ? ", " : "") << JsonString(doc.visemes->classes()[i]);
    o << "]";
  }
  o << ",\n  \"words\": [";
  for (size_t i = 0; i < a.words.size(); ++i) {
    const AlignedWord& w = a.words[i];
    o << (i ? "," : "") << "\n    {\"text\": " << JsonString(w.text) << ", \"start_s\": " << Num(w.start_s)
      << ", \"end_s\": " << Num(w.end_s) << ", \"first_phone\": " << w.first_phone << ", \"phones\": " << w.phone_count
      << ", \"source\": " << JsonString(w.source) << ", \"fit_per_frame\": " << Num(w.fit_per_frame)
      << ", \"matched\": " << (w.matched ? "true" : "false") << "}";
  }
  o << (a.words.empty() ? "]" : "\n  ]") << ",\n  \"unaligned_words\": [";
  for (size_t i = 0; i < a.unaligned_words.size(); ++i) o << (i ? ", " : "") << JsonString(a.unaligned_words[i]);
  o << "],\n  \"phones\": [";
  for (size_t i = 0; i < a.phones.size(); ++i) {
    const AlignedPhone& p = a.phones[i];
    o << (i ? "," : "") << "\n    {\"phone\": " << JsonString(p.phone) << ", \"start_s\": " << Num(p.start_s)
      << ", \"end_s\": " << Num(p.end_s) << ", \"word\": " << p.word;
    if (doc.visemes != nullptr) o << ", \"viseme\": " << JsonString(Viseme(doc.visemes, p.phone));
    o << "}";
  }
  o << (a.phones.empty() ? "]" : "\n  ]");
  if (doc.frames != nullptr) {
    o << ",\n  \"time_origin_ns\": " << doc.origin_ns << ",\n  \"frames\": [";
    for (size_t i = 0; i < doc.frames->size(); ++i) {
      const FrameLabel& f = (*doc.frames)[i];
      o << (i ? "," : "") << "\n    {\"index\": " << f.index << ", \"time_ns\": " << f.time_ns
        << ", \"phone\": " << JsonString(f.phone) << ", \"viseme\": "
        << JsonString(doc.visemes != nullptr && f.viseme >= 0 ? doc.visemes->ClassName(f.viseme) : "")
        << ", \"word\": " << f.word << "}";
    }
    o << (doc.frames->empty() ? "]" : "\n  ]");
  }
  o << "\n}\n";
  return o.str();
}

std::string ToTsv(const AlignmentDocument& doc) {
  const Alignment& a = *doc.alignment;
  std::ostringstream o;
  if (doc.frames != nullptr) {
    o << "frame\ttime_ns\tphone\tviseme\tword\n";
    for (const FrameLabel& f : *doc.frames)
      o << f.index << '\t' << f.time_ns << '\t' << f.phone << '\t'
        << (doc.visemes != nullptr && f.viseme >= 0 ? doc.visemes->ClassName(f.viseme) : "") << '\t'
        << (f.word >= 0 ? a.words[static_cast<size_t>(f.word)].text : "") << '\n';
    return o.str();
  }
  o << "tier\tstart_s\tend_s\tlabel\n";
  for (const AlignedWord& w : a.words) o << "word\t" << Num(w.start_s) << '\t' << Num(w.end_s) << '\t' << w.text << '\n';
  for (const AlignedPhone& p : a.phones) o << "phone\t" << Num(p.start_s) << '\t' << Num(p.end_s) << '\t' << p.phone << '\n';
  if (doc.visemes != nullptr)
    for (const Interval& v : VisemeIntervals(a, *doc.visemes))
      o << "viseme\t" << Num(v.start) << '\t' << Num(v.end) << '\t' << v.text << '\n';
  return o.str();
}

Expected<std::string> RenderAlignment(const AlignmentDocument& doc, const std::string& path) {
  const std::string format = AlignmentFormatOf(path);
  if (format.empty()) return Status::Error(path + ": unknown output format (expected .TextGrid, .json or .tsv)");
  return format == ".TextGrid" ? ToTextGrid(doc) : format == ".json" ? ToJson(doc) : ToTsv(doc);
}

Status WriteAlignment(const AlignmentDocument& doc, const std::string& path) {
  auto text = RenderAlignment(doc, path);
  if (!text) return text.status();
  return io::WriteFileAtomically(path, *text);
}

}  // namespace articula::speech
