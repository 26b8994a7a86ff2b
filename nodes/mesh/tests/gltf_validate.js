// Runs the Khronos glTF validator (npm package `gltf-validator`) on one file and prints a JSON
// summary: {"numErrors", "numWarnings", "numInfos", "numHints", "messages": [...]}.
// Usage: node gltf_validate.js <path of the gltf-validator module> <file.glb|file.gltf>
'use strict';
const fs = require('fs');
const path = require('path');
const [modulePath, file] = process.argv.slice(2);
if (!modulePath || !file) {
    console.error('usage: node gltf_validate.js <gltf-validator module> <file>');
    process.exit(2);
}
const validator = require(path.resolve(modulePath));
const bytes = new Uint8Array(fs.readFileSync(file));
validator
    .validateBytes(bytes, {
        uri: path.basename(file),
        maxIssues: 100,
        externalResourceFunction: (uri) =>
            new Promise((resolve, reject) =>
                fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (e, d) =>
                    e ? reject(e.toString()) : resolve(new Uint8Array(d)))),
    })
    .then((report) => {
        const i = report.issues;
        const out = {
            validatorVersion: report.validatorVersion,
            numErrors: i.numErrors,
            numWarnings: i.numWarnings,
            numInfos: i.numInfos,
            numHints: i.numHints,
            messages: i.messages.map((m) => `${['error', 'warning', 'info', 'hint'][m.severity]} ${m.code} ${m.pointer || ''}: ${m.message}`),
        };
        console.log(JSON.stringify(out, null, 1));
    })
    .catch((e) => {
        console.error(`validation failed: ${e}`);
        process.exit(1);
    });
