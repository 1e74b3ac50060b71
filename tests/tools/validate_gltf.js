// Runs the Khronos glTF Validator (npm package gltf-validator, installed into
// tests/tools/node_modules by scripts/setup) on one .glb/.gltf and prints its issue counts as
// JSON: {"errors": N, "warnings": N, "messages": ["CODE pointer message", ...]}.
const validator = require('gltf-validator');
const fs = require('fs');
const path = require('path');
const file = process.argv[2];
validator
  .validateBytes(new Uint8Array(fs.readFileSync(file)), {
    maxIssues: 100,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) =>
        fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (e, d) =>
          e ? reject(e.toString()) : resolve(new Uint8Array(d)))),
  })
  .then((r) => {
    const messages = r.issues.messages
      .filter((m) => m.severity <= 1)
      .map((m) => `${m.code} ${m.pointer || ''} ${m.message}`);
    console.log(JSON.stringify({ errors: r.issues.numErrors, warnings: r.issues.numWarnings, messages }));
  })
  .catch((e) => {
    console.error(String(e));
    process.exit(2);
  });
