#!/usr/bin/env node
// Independent MAVLink 2 encoder for tests/unit/mavlink/npm_crosscheck_test.cpp: reads a JSON array of
// {"message": "<node-mavlink class name>", "seq", "sysid", "compid", "fields": {camelCase: value}} on
// stdin and prints one hex-encoded MAVLink 2 frame per line, serialised by node-mavlink (its own
// message definitions, field ordering, CRC_EXTRA and payload truncation).
'use strict';
const { common, minimal, MavLinkProtocolV2 } = require('node-mavlink');

const classes = { ...minimal, ...common };
const bigintFields = new Set(['timeUsec']);

let input = '';
process.stdin.setEncoding('utf8');
process.stdin.on('data', (chunk) => { input += chunk; });
process.stdin.on('end', () => {
  const requests = JSON.parse(input);
  for (const r of requests) {
    const Clazz = classes[r.message];
    if (!Clazz) throw new Error(`node-mavlink has no message class ${r.message}`);
    const m = new Clazz();
    for (const [name, value] of Object.entries(r.fields)) {
      m[name] = bigintFields.has(name) ? BigInt(value) : value;
    }
    const protocol = new MavLinkProtocolV2(r.sysid, r.compid);
    process.stdout.write(protocol.serialize(m, r.seq).toString('hex') + '\n');
  }
});
