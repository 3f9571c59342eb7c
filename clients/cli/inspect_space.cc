#include "clients/cli/inspect_space.h"

#include <cstdio>
#include <sstream>

#include "pipeline/core/json_string.h"
#include "pipeline/io/mcap_reader.h"
#include "pipeline/model/viseme_space_file.h"

namespace articula::cli {

namespace {

struct MetadataNames : io::mcap::Visitor {
  bool space = false;
  void OnMetadata(const io::mcap::Metadata& m) override { space = space || m.name == "articula.viseme_space"; }
};

std::string Get(const std::map<std::string, std::string>& m, const std::string& key) {
  const auto it = m.find(key);
  return it == m.end() ? "?" : it->second;
}

}  // namespace

bool IsVisemeSpaceFile(const std::string& path) {
  MetadataNames names;
  io::mcap::ReadOptions o;
  o.skip_chunks = true;
  auto r = io::mcap::ReadFile(path, &names, o);
  return r && names.space;
}

int InspectVisemeSpace(const std::string& path, bool json) {
  auto s = model::ReadVisemeSpace(path);
  if (!s) {
    std::fprintf(stderr, "articula inspect: error: %s\n", s.message().c_str());
    return 2;
  }
  const auto& p = s->provenance;
  const int k = s->components();
  const auto share = [&](int n) {
    double sum = 0;
    for (int j = 0; j < std::min(n, k); ++j) sum += s->shape.variance[j];
    return sum / s->shape.total_weighted_variance;
  };
  if (json) {
    std::ostringstream j;
    j << "{\"file\":" << JsonString(path) << ",\"kind\":\"viseme_space\",\"created\":" << JsonString(Get(p, "created"))
      << ",\"sessions\":[";
    for (size_t i = 0; i < s->sessions.size(); ++i) j << (i ? "," : "") << JsonString(s->sessions[i]);
    j << "],\"reference\":{\"session\":" << JsonString(s->reference.session())
      << ",\"frame\":" << s->reference.frame_index() << ",\"vertices\":" << s->reference.vertex_count()
      << "},\"shape_vertices\":" << s->vertices.size() << ",\"faces\":" << s->faces.size() / 3
      << ",\"weights\":" << JsonString(s->weights_source) << ",\"components\":" << k
      << ",\"samples\":" << s->shape.samples << ",\"texture\":" << (s->texture ? "true" : "false")
      << ",\"frames\":" << s->frames.size() << ",\"variance\":[";
    for (int i = 0; i < k; ++i) j << (i ? "," : "") << s->shape.variance[i];
    j << "],\"explained\":" << share(k) << ",\"clusters\":[";
    for (size_t c = 0; c < s->clusters.size(); ++c) {
      const auto& cl = s->clusters[c];
      j << (c ? "," : "") << "{\"phone\":" << JsonString(cl.phone)
        << ",\"viseme\":" << JsonString(c < s->cluster_visemes.size() ? s->cluster_visemes[c] : "")
        << ",\"frames\":" << cl.frames << ",\"occurrences\":" << cl.occurrences << ",\"core_frames\":" << cl.core_frames
        << ",\"duration_mean_s\":" << cl.duration_mean_s << ",\"lip_gap_mean_mm\":" << cl.aperture_mean_mm
        << ",\"core_lip_gap_mean_mm\":" << cl.core_aperture_mean_mm << "}";
    }
    j << "],\"provenance\":{";
    bool first = true;
    for (const auto& [key, value] : p) {
      j << (first ? "" : ",") << JsonString(key) << ":" << JsonString(value);
      first = false;
    }
    j << "}}";
    std::printf("%s\n", j.str().c_str());
    return 0;
  }
  std::printf("%s: viseme space, created %s\n", path.c_str(), Get(p, "created").c_str());
  for (size_t i = 0; i < s->sessions.size(); ++i) std::printf("  session %zu: %s\n", i, s->sessions[i].c_str());
  std::printf("  reference: %s 3D frame %llu, %u vertices; %zu in the common crop (%zu faces)\n",
              s->reference.session().c_str(), static_cast<unsigned long long>(s->reference.frame_index()),
              s->reference.vertex_count(), s->vertices.size(), s->faces.size() / 3);
  std::printf("  frames: %s used (PCA on %d, every %s); left out: %s without transcript, %s not registered, %s outside "
              "aligned speech, %s incomplete\n",
              Get(p, "frames.used").c_str(), s->shape.samples, Get(p, "options.pca_every").c_str(),
              Get(p, "rejected.no_transcript").c_str(), Get(p, "rejected.registration_failed").c_str(),
              Get(p, "rejected.outside_speech").c_str(), Get(p, "rejected.incomplete").c_str());
  std::printf("  shape PCA: %d components, weights %s; weighted variance explained: 1: %.1f%%, 5: %.1f%%, 15: %.1f%%, "
              "all %d: %.1f%%%s\n",
              k, s->weights_source.c_str(), 100 * share(1), 100 * share(5), 100 * share(15), k, 100 * share(k),
              s->texture ? "; texture PCA too" : "");
  std::printf("  %zu phone clusters (lip gap: mean of all frames / of the core):\n", s->clusters.size());
  for (size_t c = 0; c < s->clusters.size(); ++c) {
    const auto& cl = s->clusters[c];
    std::printf("    %-4s %-8s %5d frames %4d times, %.3f s each, lip gap %5.2f / %5.2f mm\n", cl.phone.c_str(),
                c < s->cluster_visemes.size() ? s->cluster_visemes[c].c_str() : "", cl.frames, cl.occurrences,
                cl.duration_mean_s, cl.aperture_mean_mm, cl.core_aperture_mean_mm);
  }
  return 0;
}

}  // namespace articula::cli
