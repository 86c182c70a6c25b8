// Validates glTF files with the Khronos glTF validator (npm gltf-validator):
// prints one JSON line per file with its counts of errors, warnings, infos
// and hints and the messages of the first two kinds.
//   node tests/js/validate.mjs FILE...
import { readFile } from "node:fs/promises";
import { validateBytes } from "gltf-validator";

for (const file of process.argv.slice(2)) {
  const report = await validateBytes(new Uint8Array(await readFile(file)), {
    maxIssues: 100,
    externalResourceFunction: () => Promise.reject(new Error("external resources are not expected")),
  });
  const issues = report.issues;
  console.log(JSON.stringify({
    file,
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    hints: issues.numHints,
    messages: issues.messages.filter((m) => m.severity <= 1),
  }));
}
