// Reads a COPC file written by `tmls copc` with the npm package copc (an independent
// implementation, pinned in tests/npm/package.json) as a browser would: Copc.create
// (header, info VLR, WKT, extra bytes), Hierarchy.load of the root page, every node's
// points decoded (laz-perf, through copc); and compares them with the LAS tiles the
// file was made of, read with copc's LAS reader: the same points (by GPS time, unique
// in the test's tiles) with the same coordinates, intensity, GPS time and chainage,
// each point in one node only and inside that node's cube.
//
//   node copc_survey_readback.mjs NPM_CACHE_DIR COPC_FILE CLOUD_DIR
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';

const [cacheDir, file, cloudDir] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(cacheDir), 'package.json'));
const { Copc, Hierarchy, Las } = require('copc');

const fail = (msg) => { console.error(`FAIL: ${msg}`); process.exit(1); };

// The tiles: every point by its GPS time.
const expected = new Map();
const tiles = fs.readdirSync(cloudDir).filter((f) => f.endsWith('.las')).sort();
if (tiles.length === 0) fail(`no tile in ${cloudDir}`);
let wantWkt;
for (const tile of tiles) {
  const tilePath = path.join(cloudDir, tile);
  const bytes = new Uint8Array(fs.readFileSync(tilePath));
  const header = Las.Header.parse(bytes.subarray(0, 375));
  const vlrs = await Las.Vlr.walk(tilePath, header);
  const wktVlr = Las.Vlr.find(vlrs, 'LASF_Projection', 2112);
  wantWkt = Buffer.from(bytes.subarray(wktVlr.contentOffset, wktVlr.contentOffset + wktVlr.contentLength))
    .toString('latin1').replace(/\0+$/, '');
  const ebVlr = Las.Vlr.find(vlrs, 'LASF_Spec', 4);
  const eb = Las.ExtraBytes.parse(bytes.subarray(ebVlr.contentOffset, ebVlr.contentOffset + ebVlr.contentLength));
  const points = bytes.subarray(header.pointDataOffset, header.pointDataOffset + header.pointCount * header.pointDataRecordLength);
  const view = Las.View.create(points, header, eb);
  const get = ['X', 'Y', 'Z', 'GpsTime', 'Intensity', 'chainage'].map((d) => view.getter(d));
  for (let i = 0; i < view.pointCount; ++i) {
    const p = get.map((g) => g(i));
    if (expected.has(p[3])) fail(`GPS time ${p[3]} twice in the tiles`);
    expected.set(p[3], p);
  }
}

const copc = await Copc.create(file);
const { header, info, wkt, eb } = copc;
if (header.majorVersion !== 1 || header.minorVersion !== 4 || header.pointDataRecordFormat !== 6) {
  fail(`LAS ${header.majorVersion}.${header.minorVersion} format ${header.pointDataRecordFormat}`);
}
if (header.pointCount !== expected.size) fail(`header count ${header.pointCount}, tiles ${expected.size}`);
if (wkt !== wantWkt) fail(`WKT "${wkt}" != "${wantWkt}"`);
if (eb.length !== 1 || eb[0].name !== 'chainage' || eb[0].type !== 'float' || eb[0].length !== 8) {
  fail(`extra bytes ${JSON.stringify(eb)}`);
}
let tMin = Infinity, tMax = -Infinity;
for (const t of expected.keys()) { tMin = Math.min(tMin, t); tMax = Math.max(tMax, t); }
if (info.gpsTimeRange[0] !== tMin || info.gpsTimeRange[1] !== tMax) {
  fail(`GPS time range ${info.gpsTimeRange} != ${tMin},${tMax}`);
}
for (let k = 0; k < 3; ++k) {
  if (info.cube[k] > header.min[k] + 1e-9 || info.cube[k + 3] < header.max[k] - 1e-9) {
    fail(`axis ${k}: cube ${info.cube[k]}..${info.cube[k + 3]} does not hold the bounds ${header.min[k]}..${header.max[k]}`);
  }
}

const { nodes, pages } = await Hierarchy.load(file, info.rootHierarchyPage);
if (Object.keys(pages).length !== 0) fail(`child pages ${JSON.stringify(pages)}`);
if (!nodes['0-0-0-0']) fail('no root node');
const seen = new Set();
const tol = 0.5 * header.scale[0] + 1e-9;
let worst = 0;
let depth = 0;
for (const [key, node] of Object.entries(nodes)) {
  const [d, x, y, z] = key.split('-').map(Number);
  depth = Math.max(depth, d);
  if (d > 0 && !nodes[`${d - 1}-${x >> 1}-${y >> 1}-${z >> 1}`]) fail(`node ${key} without its parent`);
  if (node.pointCount <= 0) fail(`node ${key}: ${node.pointCount} points`);
  const side = (info.cube[3] - info.cube[0]) / 2 ** d;
  const lo = [info.cube[0] + x * side, info.cube[1] + y * side, info.cube[2] + z * side];
  const view = await Copc.loadPointDataView(file, copc, node);
  if (view.pointCount !== node.pointCount) fail(`node ${key}: view of ${view.pointCount} points, entry ${node.pointCount}`);
  const get = ['X', 'Y', 'Z', 'GpsTime', 'Intensity', 'chainage'].map((n) => view.getter(n));
  for (let i = 0; i < view.pointCount; ++i) {
    const p = get.map((g) => g(i));
    for (let k = 0; k < 3; ++k) {
      if (p[k] < lo[k] - tol || p[k] > lo[k] + side + tol) fail(`node ${key}: point ${i} axis ${k} = ${p[k]} outside ${lo[k]}..${lo[k] + side}`);
    }
    const w = expected.get(p[3]);
    if (!w) fail(`node ${key}: point ${i} at GPS time ${p[3]} is not in the tiles`);
    if (seen.has(p[3])) fail(`node ${key}: point at GPS time ${p[3]} in two nodes`);
    seen.add(p[3]);
    for (let k = 0; k < 3; ++k) {
      worst = Math.max(worst, Math.abs(p[k] - w[k]));
      if (Math.abs(p[k] - w[k]) > tol) fail(`node ${key}: point ${i} axis ${k}: ${p[k]} vs ${w[k]}`);
    }
    if (p[4] !== w[4] || p[5] !== w[5]) fail(`node ${key}: point ${i}: intensity/chainage ${p[4]},${p[5]} vs ${w[4]},${w[5]}`);
  }
}
if (seen.size !== expected.size) fail(`${seen.size} points in the nodes, ${expected.size} in the tiles`);
console.log(`copc read ${Object.keys(nodes).length} nodes (levels 0 to ${depth}) holding the ${seen.size} points of ` +
  `${tiles.length} tiles, each once, inside its node (max coordinate difference ${(worst * 1000).toFixed(4)} mm)`);
