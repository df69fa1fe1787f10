// Validates .glb files with the Khronos glTF-Validator and prints its report.
// Exit code: 0 when no file has errors, 1 otherwise, 2 on usage errors.
import { readFile } from 'node:fs/promises';
import validator from 'gltf-validator';

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node validate.mjs FILE.glb...');
  process.exit(2);
}
let errors = 0;
for (const file of files) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, { uri: file, maxIssues: 100 });
  const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
  console.log(`${file}: ${numErrors} error(s), ${numWarnings} warning(s), ${numInfos} info(s), ${numHints} hint(s)`);
  for (const m of messages) {
    console.log(`  [${['error', 'warning', 'info', 'hint'][m.severity]}] ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
  errors += numErrors;
}
process.exit(errors > 0 ? 1 : 0);
