#include "pipeline/speech/festival.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace articula::speech {

namespace fs = std::filesystem;

namespace {

// A Scheme string literal: quotes and backslashes escaped, control
// characters (newlines in a sentence file) turned into spaces.
std::string SchemeString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += static_cast<unsigned char>(c) < 0x20 ? ' ' : c;
  }
  return out + "\"";
}

}  // namespace

Expected<Utterance> Synthesize(const std::string& text, const std::string& voice) {
  if (voice.empty() || voice.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos)
    return Status::Error("festival: voice '" + voice + "': expected a voice name such as kal_diphone");
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) return Status::Error("festival: empty text");
  std::error_code ec;
  const fs::path dir = fs::temp_directory_path() / ("articula_festival_" + std::to_string(::getpid()) + "_" +
                                                   std::to_string(std::rand()));
  fs::create_directories(dir, ec);
  if (ec) return Status::Error("festival: cannot create scratch directory " + dir.string());
  struct Cleanup {
    fs::path d;
    ~Cleanup() {
      std::error_code e;
      fs::remove_all(d, e);
    }
  } cleanup{dir};
  const fs::path script = dir / "say.scm", wav = dir / "say.wav", segs = dir / "say.segs", log = dir / "log.txt";
  {
    std::ofstream s(script);
    s << "(voice_" << voice << ")\n"
      << "(set! utt (Utterance Text " << SchemeString(text) << "))\n"
      << "(utt.synth utt)\n"
      << "(utt.save.wave utt " << SchemeString(wav.string()) << " 'riff)\n"
      << "(utt.save.segs utt " << SchemeString(segs.string()) << ")\n";
  }
  const std::string cmd = "festival --batch " + script.string() + " >" + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0 || !fs::exists(wav) || !fs::exists(segs)) {
    std::ifstream l(log);
    std::string first;
    std::getline(l, first);
    return Status::Error("festival failed with voice " + voice +
                         " (is Debian's festival with festvox-kallpc16k, or festvox-kdlpc16k for ked_diphone, installed?)" +
                         (first.empty() ? std::string() : ": " + first));
  }
  Utterance u;
  u.text = text;
  auto audio = io::ReadAudio(wav.string());
  if (!audio) return audio.status();
  u.audio = *audio;
  std::ifstream in(segs);
  std::stringstream buf;
  buf << in.rdbuf();
  auto phones = speech::ParseFestivalSegs(buf.str(), "festival segments");
  if (!phones) return phones.status();
  u.phones = *phones;
  return u;
}

}  // namespace articula::speech
