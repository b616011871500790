// Decodes LAZ files with the npm package laz-perf (LASzip's codec compiled to
// WebAssembly, an independent implementation pinned in tests/npm/package.json) and
// checks that every point record is byte for byte the record of the LAS file of the
// same data (LAS 1.0 to 1.4, any point format laz-perf reads).
//
//   node lazperf_readback.mjs NPM_CACHE_DIR FILE.laz FILE.las [FILE.laz FILE.las ...]
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';

const [cacheDir, ...files] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(cacheDir), 'package.json'));
const { createLazPerf } = require('laz-perf');

const fail = (msg) => { console.error(`FAIL: ${msg}`); process.exit(1); };
if (files.length === 0 || files.length % 2 !== 0) fail('give pairs of FILE.laz FILE.las');

const LazPerf = await createLazPerf();
let total = 0;
for (let f = 0; f < files.length; f += 2) {
  const lazFile = files[f], lasFile = files[f + 1];
  const laz = new Uint8Array(fs.readFileSync(lazFile));
  const las = new Uint8Array(fs.readFileSync(lasFile));
  const lasView = new DataView(las.buffer, las.byteOffset, las.byteLength);
  const lasOffset = lasView.getUint32(96, true);
  const lasLength = lasView.getUint16(105, true);
  // LAS 1.4: the 64-bit count; before, the legacy 32-bit one.
  const lasCount = las[25] >= 4 ? Number(lasView.getBigUint64(247, true)) : lasView.getUint32(107, true);

  const filePtr = LazPerf._malloc(laz.byteLength);
  LazPerf.HEAPU8.set(laz, filePtr);
  const reader = new LazPerf.LASZip();
  reader.open(filePtr, laz.byteLength);
  const count = reader.getCount();
  const length = reader.getPointLength();
  const format = reader.getPointFormat();
  if (count !== lasCount) fail(`${lazFile}: laz-perf counts ${count} points, the LAS ${lasCount}`);
  if (length !== lasLength) fail(`${lazFile}: record length ${length}, the LAS ${lasLength}`);
  if (format !== las[104]) fail(`${lazFile}: point format ${format}, the LAS ${las[104]}`);
  const pointPtr = LazPerf._malloc(length);
  for (let i = 0; i < count; ++i) {
    reader.getPoint(pointPtr);
    const got = LazPerf.HEAPU8.subarray(pointPtr, pointPtr + length);
    const want = las.subarray(lasOffset + i * length, lasOffset + (i + 1) * length);
    for (let k = 0; k < length; ++k) {
      if (got[k] !== want[k]) fail(`${lazFile}: point ${i} byte ${k}: laz-perf ${got[k]}, LAS ${want[k]}`);
    }
  }
  LazPerf._free(pointPtr);
  reader.delete();
  LazPerf._free(filePtr);
  total += count;
  console.log(`laz-perf decoded ${count} points of ${lazFile} (format ${format}, ${length} bytes): every record equals ${path.basename(lasFile)}'s; ` +
    `LAZ ${laz.byteLength} bytes = ${(100 * laz.byteLength / las.byteLength).toFixed(1)} % of LAS`);
}
console.log(`laz-perf agrees on ${total} points in ${files.length / 2} files`);
