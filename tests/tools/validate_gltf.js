// Runs the Khronos glTF-Validator on one .glb/.gltf and prints "errors N warnings M", then each error.
// Exit code: 0 when it ran (whatever it found), 2 when it could not run.
const fs = require('fs');
const path = require('path');
let validator;
try {
  validator = require(path.join(__dirname, 'node_modules', 'gltf-validator'));
} catch (e) {
  console.error('gltf-validator is not installed (npm ci --prefix tests/tools)');
  process.exit(2);
}
const file = process.argv[2];
if (!file) {
  console.error('usage: node validate_gltf.js FILE');
  process.exit(2);
}
const bytes = new Uint8Array(fs.readFileSync(file));
validator.validateBytes(bytes, { maxIssues: 100 }).then((report) => {
  const n = report.issues;
  console.log(`errors ${n.numErrors} warnings ${n.numWarnings}`);
  for (const m of n.messages) {
    if (m.severity === 0) console.log(`error ${m.code} ${m.pointer || ''}: ${m.message}`);
  }
}).catch((e) => {
  console.error('validator failed: ' + e);
  process.exit(2);
});
