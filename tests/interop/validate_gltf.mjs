// Validates a .glb or .gltf file with the Khronos glTF Validator (npm
// gltf-validator, the validator the glTF ecosystem checks assets with) and
// prints its findings as one JSON line for the C++ test to check: counts per
// severity and every message. Exit code 1 when the report has errors, 2 when
// the file could not be validated at all (unreadable, not glTF).
import { readFile } from "node:fs/promises";
import { validateBytes, version } from "gltf-validator";

const severities = ["error", "warning", "info", "hint"];
const path = process.argv[2];
if (!path) {
  console.log(JSON.stringify({ failure: "usage: node validate_gltf.mjs FILE.glb" }));
  process.exit(2);
}
let report;
try {
  const bytes = new Uint8Array(await readFile(path));
  report = await validateBytes(bytes, { uri: path, maxIssues: 0, writeTimestamp: false });
} catch (e) {
  console.log(JSON.stringify({ validator: version(), failure: String(e) }));
  process.exit(2);
}
const issues = report.issues;
const info = report.info ?? {};
console.log(
  JSON.stringify({
    validator: version(),
    numErrors: issues.numErrors,
    numWarnings: issues.numWarnings,
    numInfos: issues.numInfos,
    numHints: issues.numHints,
    truncated: issues.truncated,
    messages: issues.messages.map((m) => ({
      severity: severities[m.severity] ?? String(m.severity),
      code: m.code,
      message: m.message,
      ...(m.pointer !== undefined ? { pointer: m.pointer } : {}),
      ...(m.offset !== undefined ? { offset: m.offset } : {}),
    })),
    info: {
      generator: info.generator,
      drawCallCount: info.drawCallCount,
      totalVertexCount: info.totalVertexCount,
      totalTriangleCount: info.totalTriangleCount,
      hasMorphTargets: info.hasMorphTargets,
      animationCount: info.animationCount,
      hasMaterials: info.hasMaterials,
    },
  }),
);
process.exit(issues.numErrors > 0 ? 1 : 0);
