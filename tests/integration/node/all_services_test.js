#!/usr/bin/env node
// Integration test of the seven cell services, seen from outside through clients nobody in this
// project wrote: @grpc/grpc-js and grpc-js-reflection-client (which speaks
// grpc.reflection.v1alpha.ServerReflection, the only reflection version Debian's gRPC C++ 1.51
// serves). No .proto file of ours is read here: every descriptor comes from server reflection.
//
//   node all_services_test.js [--bin-dir DIR] [--config-dir DIR] [--keep-tmp]
//
// Defaults: ../../../build/bin and ../../../config relative to this script.
//
// For each service, started on port 0 (gRPC and metrics) in dependency order with a ready file
// in a fresh temp dir:
//   ready file names the service, its pid and the real ports
//   grpc.health.v1.Health/Check "" (and each own API name) is SERVING, called through the
//     descriptor the server itself returns by reflection
//   reflection lists grpc.health.v1.Health, cell.admin.v1.Admin and the service's own API
//   cell.admin.v1.Admin/GetInfo, called by name, names the service and the real port
//   one RPC of each of its own API services, not built yet, called by name, is UNIMPLEMENTED
//   (for a fully built API: real calls by name answer their expected code)
//   /metrics has grpc_server_handled_total{method=GetInfo,code="OK"} and
//     grpc_server_handling_seconds for GetInfo
// then SIGTERM to all: each exits with code 0 within 10 s.
//
// Prints one line per check; on the first failure prints the reason (and the service's stderr
// tail), kills every child and exits 1. Children are killed on every exit path.
'use strict';

const assert = require('node:assert/strict');
const { spawn } = require('node:child_process');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');

const grpc = require('@grpc/grpc-js');
const { GrpcReflection } = require('grpc-js-reflection-client');

// ---------------------------------------------------------------------------------------------
// What the cell is (conventions of issue 2; API names from protos/cell/*/v1/*.proto).
//
// `own`: the full names of the service's own API services, all of which reflection must list.
// `unimplemented`: unary RPCs of that API (one per API service) that no issue has built yet;
//   each must answer UNIMPLEMENTED (code 12), and /metrics must count it so. When the issue
//   that implements one lands, pick another RPC that is still unimplemented, or replace the
//   check by a real call.
// `calls` (optional): unary RPCs of a built API called by name with `request`; each must answer
//   `code` ('OK' or a status name) and, when `details` is given, a message containing it.
// `deps`: flags that point the service at the instances started before it (never at the
//   default ports, where a `tools/cell up` cell may be running).
const SERVICES = [
  {
    id: 'robot-sim', bin: 'cell-robot-sim',
    own: ['cell.robot.v1.Robot', 'cell.sim.v1.SimControl'],
    // Every Robot and SimControl RPC is built (issue 3).
    unimplemented: [],
    deps: {},
  },
  {
    id: 'calibration', bin: 'cell-calibration',
    own: ['cell.calibration.v1.Calibration'],
    unimplemented: ['cell.calibration.v1.Calibration/CalibrateHandEye'],
    deps: {},
  },
  {
    id: 'motion', bin: 'cell-motion',
    own: ['cell.motion.v1.MotionPlanner'],
    // Every MotionPlanner RPC is built (issue 4).
    unimplemented: [],
    deps: {},
  },
  {
    id: 'perception', bin: 'cell-perception',
    own: ['cell.perception.v1.Perception'],
    // Every Perception RPC is built (issue 5): DetectParts, LocateFixture, LocateStation,
    // LoadPartModel, ListPartModels. Its part models load in the background after SERVING.
    unimplemented: [],
    // Real calls instead: the library listing answers, and a request without a frame is
    // refused naming the field (no frame is needed to see the service validate).
    calls: [
      { rpc: 'cell.perception.v1.Perception/ListPartModels', request: {}, code: 'OK' },
      { rpc: 'cell.perception.v1.Perception/DetectParts', request: {}, code: 'INVALID_ARGUMENT',
        details: 'frame is unset' },
    ],
    deps: {},
  },
  {
    id: 'grasp', bin: 'cell-grasp',
    own: ['cell.grasp.v1.GraspPlanner'],
    // Every GraspPlanner RPC is built (issue 6): PlanGrasps, PlanPlacement.
    unimplemented: [],
    // Real calls instead: requests without parts or without a part type are refused naming the
    // field (no motion call, nothing planned).
    calls: [
      { rpc: 'cell.grasp.v1.GraspPlanner/PlanGrasps', request: {}, code: 'INVALID_ARGUMENT',
        details: 'parts is empty' },
      { rpc: 'cell.grasp.v1.GraspPlanner/PlanPlacement', request: {}, code: 'INVALID_ARGUMENT',
        details: "part_type = '' is not in the part library" },
    ],
    deps: { '--motion-address': 'motion' },
  },
  {
    id: 'supervisor', bin: 'cell-supervisor',
    own: ['cell.supervisor.v1.Supervisor'],
    // Task plans and the flight recorder are not built yet (issue 7 items 7-8).
    unimplemented: ['cell.supervisor.v1.Supervisor/ValidateTaskPlan'],
    // A command without its value is refused naming the field; the cell starts STOPPED.
    calls: [
      { rpc: 'cell.supervisor.v1.Supervisor/SendCommand', request: {}, code: 'INVALID_ARGUMENT',
        details: 'command: PACKML_COMMAND_UNSPECIFIED is not a command' },
      { rpc: 'cell.supervisor.v1.Supervisor/RunCycles', request: { cycles: 1 },
        code: 'FAILED_PRECONDITION', details: 'RunCycles needs state IDLE; the state is STOPPED' },
    ],
    deps: {
      '--robot-address': 'robot-sim',
      '--perception-address': 'perception',
      '--grasp-address': 'grasp',
      '--motion-address': 'motion',
      '--calibration-address': 'calibration',
    },
  },
  {
    id: 'gateway', bin: 'cell-gateway',
    own: ['cell.gateway.v1.Gateway'],
    unimplemented: ['cell.gateway.v1.Gateway/GetMesView'],
    deps: { '--supervisor-address': 'supervisor' },
  },
];

const READY_TIMEOUT_MS = 60_000;
const EXIT_TIMEOUT_MS = 10_000;
const RPC_DEADLINE_MS = 10_000;
const HTTP_TIMEOUT_MS = 10_000;
const GRPC_UNIMPLEMENTED = grpc.status.UNIMPLEMENTED; // 12
const STDERR_TAIL_BYTES = 4000;

// Options of the package objects built from reflected descriptors (proto-loader semantics).
const LOADER_OPTIONS = { keepCase: true, longs: String, enums: String, defaults: true, oneofs: true };

// ---------------------------------------------------------------------------------------------
// Command line.

function parseArgs(argv) {
  const here = __dirname;
  const opts = {
    binDir: path.resolve(here, '../../../build/bin'),
    configDir: path.resolve(here, '../../../config'),
    keepTmp: false,
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) usage(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '--bin-dir') opts.binDir = path.resolve(value());
    else if (a.startsWith('--bin-dir=')) opts.binDir = path.resolve(a.slice('--bin-dir='.length));
    else if (a === '--config-dir') opts.configDir = path.resolve(value());
    else if (a.startsWith('--config-dir=')) opts.configDir = path.resolve(a.slice('--config-dir='.length));
    else if (a === '--keep-tmp') opts.keepTmp = true;
    else if (a === '-h' || a === '--help') usage(null);
    else usage(`unknown argument '${a}'`);
  }
  return opts;
}

function usage(error) {
  const text = 'usage: node all_services_test.js [--bin-dir DIR] [--config-dir DIR] [--keep-tmp]\n' +
    '  --bin-dir DIR     where the cell-* binaries are (default ../../../build/bin)\n' +
    '  --config-dir DIR  where <id>.yaml are (default ../../../config)\n' +
    '  --keep-tmp        keep the temp dir (ready files, logs) also on success\n';
  if (error) {
    process.stderr.write(`all_services_test: ${error}\n${text}`);
    process.exit(2);
  }
  process.stdout.write(text);
  process.exit(0);
}

// ---------------------------------------------------------------------------------------------
// Reporting, children and cleanup.

const children = new Map(); // id -> { id, proc, stderrTail, exited, exitCode, exitSignal, ... }
let tmpDir = null;
let keepTmp = false;
let passed = 0;
let finished = false;

class CheckFailure extends Error {
  constructor(service, what, reason) {
    super(`${service}: ${what}: ${reason}`);
    this.service = service;
  }
}

function ok(service, what) {
  passed++;
  process.stdout.write(`ok - ${service}: ${what}\n`);
}

function killAll(signal) {
  for (const c of children.values()) {
    if (!c.exited) {
      try { c.proc.kill(signal); } catch (_) { /* already gone */ }
    }
  }
}

function stderrTail(id) {
  const c = children.get(id);
  if (!c) return '';
  const text = c.stderrTail.toString('utf8').trimEnd();
  if (!text) return `  (${id} wrote nothing to stderr)`;
  return text.split('\n').map((l) => `  ${id} stderr| ${l}`).join('\n');
}

function fail(err) {
  if (finished) return;
  finished = true;
  const reason = err instanceof Error ? err.message : String(err);
  process.stdout.write(`not ok - ${reason}\n`);
  if (err && err.service && children.has(err.service)) {
    process.stdout.write(`${stderrTail(err.service)}\n`);
  } else if (!(err instanceof CheckFailure) && err && err.stack) {
    process.stdout.write(`${err.stack}\n`);
  }
  killAll('SIGKILL');
  if (tmpDir) process.stdout.write(`# logs and ready files kept in ${tmpDir}\n`);
  process.stdout.write(`${passed} passed, 1 failed\n`);
  process.exit(1);
}

process.on('exit', () => {
  // Last resort: no child survives this process, whatever path led here.
  killAll('SIGKILL');
});
for (const sig of ['SIGINT', 'SIGTERM', 'SIGHUP']) {
  process.on(sig, () => fail(new CheckFailure('test', 'signal', `interrupted by ${sig}`)));
}
process.on('uncaughtException', (e) => fail(e));
process.on('unhandledRejection', (e) => fail(e));

function sleep(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

// Rejects with `message` when `promise` has not settled within `ms`.
function within(ms, promise, message) {
  let timer;
  return Promise.race([
    promise,
    new Promise((_, reject) => { timer = setTimeout(() => reject(new Error(message)), ms); }),
  ]).finally(() => clearTimeout(timer));
}

function deadline() {
  return new Date(Date.now() + RPC_DEADLINE_MS);
}

// ---------------------------------------------------------------------------------------------
// Starting a service and waiting for its ready file.

function startService(svc, opts, started) {
  const exe = path.join(opts.binDir, svc.bin);
  const config = path.join(opts.configDir, `${svc.id}.yaml`);
  const readyFile = path.join(tmpDir, `${svc.id}.ready`);
  const args = [
    '--config', config,
    '--grpc-address', '127.0.0.1:0',
    '--metrics-address', '127.0.0.1:0',
    '--ready-file', readyFile,
    '--log-level', 'warn',
  ];
  for (const [flag, depId] of Object.entries(svc.deps)) {
    args.push(flag, started.get(depId).grpc_address);
  }
  const log = fs.createWriteStream(path.join(tmpDir, `${svc.id}.log`));
  log.write(`$ ${exe} ${args.join(' ')}\n`);
  const proc = spawn(exe, args, { cwd: tmpDir, stdio: ['ignore', 'pipe', 'pipe'] });
  const c = {
    id: svc.id, proc, readyFile, args, exited: false, exitCode: null, exitSignal: null,
    stderrTail: Buffer.alloc(0), spawnError: null,
  };
  c.exitPromise = new Promise((resolve) => {
    proc.on('exit', (code, signal) => {
      c.exited = true;
      c.exitCode = code;
      c.exitSignal = signal;
      resolve();
    });
  });
  proc.on('error', (e) => { c.spawnError = e; c.exited = true; });
  const keepTail = (chunk) => {
    log.write(chunk);
    c.stderrTail = Buffer.concat([c.stderrTail, chunk]);
    if (c.stderrTail.length > STDERR_TAIL_BYTES) {
      c.stderrTail = c.stderrTail.subarray(c.stderrTail.length - STDERR_TAIL_BYTES);
    }
  };
  proc.stderr.on('data', keepTail);
  proc.stdout.on('data', (chunk) => log.write(chunk));
  children.set(svc.id, c);
  return c;
}

function describeExit(c) {
  if (c.spawnError) return `could not be started: ${c.spawnError.message}`;
  return c.exitSignal ? `was killed by ${c.exitSignal}` : `exited with code ${c.exitCode}`;
}

async function waitReady(svc) {
  const c = children.get(svc.id);
  const t0 = Date.now();
  for (;;) {
    if (c.exited) {
      throw new CheckFailure(svc.id, 'start', `${svc.bin} ${describeExit(c)} before writing ` +
        `its ready file ${c.readyFile}`);
    }
    let text = null;
    try {
      text = fs.readFileSync(c.readyFile, 'utf8');
    } catch (e) {
      if (e.code !== 'ENOENT') throw e;
    }
    if (text !== null) {
      let ready;
      try {
        ready = JSON.parse(text);
      } catch (e) {
        throw new CheckFailure(svc.id, 'ready file', `${c.readyFile} is not JSON ` +
          `(${e.message}): ${JSON.stringify(text)}`);
      }
      return { ready, ms: Date.now() - t0 };
    }
    if (Date.now() - t0 > READY_TIMEOUT_MS) {
      throw new CheckFailure(svc.id, 'start', `no ready file ${c.readyFile} after ` +
        `${READY_TIMEOUT_MS / 1000} s (process still running, pid ${c.proc.pid})`);
    }
    await sleep(50);
  }
}

function checkReadyFile(svc, ready) {
  const c = children.get(svc.id);
  const what = 'ready file';
  const problem = (m) => new CheckFailure(svc.id, what, `${m}; ready file: ${JSON.stringify(ready)}`);
  if (ready.service !== svc.id) throw problem(`service is ${JSON.stringify(ready.service)}, expected "${svc.id}"`);
  if (ready.pid !== c.proc.pid) throw problem(`pid is ${ready.pid}, the child's pid is ${c.proc.pid}`);
  for (const k of ['grpc', 'metrics']) {
    const port = ready[`${k}_port`];
    const address = ready[`${k}_address`];
    if (!Number.isInteger(port) || port <= 0 || port > 65535) throw problem(`${k}_port ${port} is not a real port`);
    if (typeof address !== 'string' || !address.endsWith(`:${port}`)) {
      throw problem(`${k}_address ${JSON.stringify(address)} does not end with :${port}`);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Calls through reflection-derived descriptors.

// Walks "a.b.C" through a grpc-js package object.
function lookup(pkg, fullName) {
  let node = pkg;
  for (const part of fullName.split('.')) {
    if (node === undefined || node === null || !(part in node)) return undefined;
    node = node[part];
  }
  return node;
}

// A grpc-js client for `serviceName`, built only from what the server's reflection returns.
async function reflectedClient(refl, address, serviceName) {
  let descriptor;
  try {
    descriptor = await refl.getDescriptorBySymbol(serviceName, new grpc.Metadata(), { deadline: deadline() });
  } catch (e) {
    throw new Error(`reflection has no descriptor for ${serviceName}: ${e.message}`);
  }
  const pkg = descriptor.getPackageObject(LOADER_OPTIONS);
  const Ctor = lookup(pkg, serviceName);
  if (typeof Ctor !== 'function' || !Ctor.service) {
    throw new Error(`the descriptor that reflection returned for ${serviceName} defines no such service`);
  }
  return new Ctor(address, grpc.credentials.createInsecure());
}

// Unary call of `method` by name; resolves { error, response }.
function callByName(client, serviceName, method, request) {
  const def = client.constructor.service[method];
  if (!def) {
    const have = Object.keys(client.constructor.service).filter((m) => /^[A-Z]/.test(m));
    throw new Error(`${serviceName} has no method ${method} in its reflected descriptor ` +
      `(it has: ${have.join(', ') || 'none'})`);
  }
  if (def.requestStream || def.responseStream) {
    throw new Error(`${serviceName}/${method} is a streaming method; this test calls unary ones`);
  }
  return new Promise((resolve) => {
    client[method](request, new grpc.Metadata(), { deadline: deadline() }, (error, response) => {
      resolve({ error, response });
    });
  });
}

function statusName(code) {
  return Object.keys(grpc.status).find((k) => grpc.status[k] === code) || String(code);
}

// ---------------------------------------------------------------------------------------------
// Metrics.

async function scrape(metricsAddress) {
  const url = `http://${metricsAddress}/metrics`;
  let res;
  try {
    res = await fetch(url, { signal: AbortSignal.timeout(HTTP_TIMEOUT_MS) });
  } catch (e) {
    throw new Error(`GET ${url} failed: ${e.cause ? e.cause.message : e.message}`);
  }
  const body = await res.text();
  if (res.status !== 200) throw new Error(`GET ${url} answered HTTP ${res.status}: ${body.slice(0, 300)}`);
  return { url, body };
}

// Samples of the Prometheus text format: [{ name, labels: {k: v}, value }].
function parseSamples(body) {
  const samples = [];
  for (const line of body.split('\n')) {
    if (!line || line.startsWith('#')) continue;
    const m = /^([a-zA-Z_:][a-zA-Z0-9_:]*)(?:\{(.*)\})?\s+(\S+)/.exec(line);
    if (!m) continue;
    const labels = {};
    const re = /([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"/g;
    let l;
    while ((l = re.exec(m[2] || '')) !== null) labels[l[1]] = l[2].replace(/\\(.)/g, '$1');
    samples.push({ name: m[1], labels, value: Number(m[3]), line });
  }
  return samples;
}

// The method label of a call to /pkg.Service/Method, with or without the leading slash.
function isMethod(label, fullMethod) {
  return label === `/${fullMethod}` || label === fullMethod;
}

function checkMetrics(svc, body, url, getInfoCalls, unimplementedMethods) {
  const samples = parseSamples(body);
  const what = 'metrics';
  const handled = samples.filter((s) => s.name === 'grpc_server_handled_total');
  const show = (list) => list.slice(0, 12).map((s) => `    ${s.line}`).join('\n') || '    (none)';
  if (handled.length === 0) {
    throw new CheckFailure(svc.id, what, `${url} has no grpc_server_handled_total sample; ` +
      `it has:\n${show(samples)}`);
  }
  const getInfo = 'cell.admin.v1.Admin/GetInfo';
  const okGetInfo = handled.find((s) => isMethod(s.labels.method, getInfo) && s.labels.code === 'OK');
  if (!okGetInfo) {
    throw new CheckFailure(svc.id, what, `${url} has no grpc_server_handled_total{method="/${getInfo}",` +
      `code="OK"}; its grpc_server_handled_total samples are:\n${show(handled)}`);
  }
  if (!(okGetInfo.value >= getInfoCalls)) {
    throw new CheckFailure(svc.id, what, `grpc_server_handled_total for ${getInfo} code OK is ` +
      `${okGetInfo.value}, but ${getInfoCalls} call(s) were made: ${okGetInfo.line}`);
  }
  ok(svc.id, `${url}: ${okGetInfo.line}`);

  for (const m of unimplementedMethods) {
    const unimpl = handled.find((s) => isMethod(s.labels.method, m) && s.labels.code === 'UNIMPLEMENTED');
    if (!unimpl || !(unimpl.value >= 1)) {
      throw new CheckFailure(svc.id, what, `${url} has no grpc_server_handled_total{method=` +
        `"/${m}",code="UNIMPLEMENTED"} >= 1 after that call; its ` +
        `grpc_server_handled_total samples are:\n${show(handled)}`);
    }
    ok(svc.id, `metrics count the unimplemented call: ${unimpl.line}`);
  }

  const seconds = samples.filter((s) => /^grpc_server_handling_seconds(_count|_sum|_bucket)?$/.test(s.name) &&
    isMethod(s.labels.method, getInfo));
  const count = seconds.find((s) => s.name === 'grpc_server_handling_seconds_count' ||
    s.name === 'grpc_server_handling_seconds');
  if (!count) {
    const any = samples.filter((s) => s.name.startsWith('grpc_server_handling_seconds'));
    throw new CheckFailure(svc.id, what, `${url} has no grpc_server_handling_seconds(_count) for ` +
      `method ${getInfo}; its grpc_server_handling_seconds samples are:\n${show(any)}`);
  }
  if (!(count.value >= getInfoCalls)) {
    throw new CheckFailure(svc.id, what, `grpc_server_handling_seconds count for ${getInfo} is ` +
      `${count.value}, expected >= ${getInfoCalls}: ${count.line}`);
  }
  ok(svc.id, `metrics have grpc_server_handling_seconds for GetInfo (${count.line})`);
}

// ---------------------------------------------------------------------------------------------
// The checks of one running service.

async function checkService(svc, ready) {
  const address = ready.grpc_address;
  const clients = [];
  const refl = new GrpcReflection(address, grpc.credentials.createInsecure());
  try {
    // (b) reflection lists the services.
    let listed;
    try {
      listed = await refl.listServices('*', new grpc.Metadata(), { deadline: deadline() });
    } catch (e) {
      throw new CheckFailure(svc.id, 'reflection', `grpc.reflection.v1alpha.ServerReflection at ` +
        `${address} did not list services: ${e.message}`);
    }
    const expected = ['grpc.health.v1.Health', 'cell.admin.v1.Admin', ...svc.own];
    const missing = expected.filter((s) => !listed.includes(s));
    if (missing.length) {
      throw new CheckFailure(svc.id, 'reflection', `the list lacks ${missing.join(', ')}; ` +
        `it is [${listed.join(', ')}]`);
    }
    ok(svc.id, `reflection lists ${listed.slice().sort().join(', ')}`);

    // (a) Health/Check "" through the reflected grpc.health.v1 descriptor, then for each API.
    let health;
    try {
      health = await reflectedClient(refl, address, 'grpc.health.v1.Health');
    } catch (e) {
      throw new CheckFailure(svc.id, 'health', e.message);
    }
    clients.push(health);
    for (const name of ['', ...svc.own]) {
      const { error, response } = await callByName(health, 'grpc.health.v1.Health', 'Check', { service: name });
      if (error) {
        throw new CheckFailure(svc.id, 'health', `Check(service=${JSON.stringify(name)}) failed: ` +
          `${statusName(error.code)} ${error.details}`);
      }
      if (response.status !== 'SERVING') {
        throw new CheckFailure(svc.id, 'health', `Check(service=${JSON.stringify(name)}) is ` +
          `${response.status}, expected SERVING`);
      }
      ok(svc.id, `grpc.health.v1.Health/Check(${JSON.stringify(name)}) via reflected descriptor is SERVING`);
    }

    // Every own API resolves through reflection with its methods.
    for (const name of svc.own) {
      let methods;
      try {
        methods = await refl.listMethods(name, new grpc.Metadata(), { deadline: deadline() });
      } catch (e) {
        throw new CheckFailure(svc.id, 'reflection', `no descriptor for ${name}: ${e.message}`);
      }
      if (!methods.length) throw new CheckFailure(svc.id, 'reflection', `${name} has no methods`);
      ok(svc.id, `reflection describes ${name} (${methods.map((m) => m.name).join(', ')})`);
    }

    // (c) cell.admin.v1.Admin/GetInfo by name.
    let admin;
    try {
      admin = await reflectedClient(refl, address, 'cell.admin.v1.Admin');
    } catch (e) {
      throw new CheckFailure(svc.id, 'GetInfo', e.message);
    }
    clients.push(admin);
    const info = await callByName(admin, 'cell.admin.v1.Admin', 'GetInfo', {});
    if (info.error) {
      throw new CheckFailure(svc.id, 'GetInfo', `cell.admin.v1.Admin/GetInfo failed: ` +
        `${statusName(info.error.code)} ${info.error.details}`);
    }
    const r = info.response;
    const problems = [];
    if (r.service !== svc.id) problems.push(`service is ${JSON.stringify(r.service)}, expected "${svc.id}"`);
    if (!String(r.grpc_address).endsWith(`:${ready.grpc_port}`)) {
      problems.push(`grpc_address ${JSON.stringify(r.grpc_address)} does not end with :${ready.grpc_port}`);
    }
    if (String(r.pid) !== String(ready.pid)) problems.push(`pid is ${r.pid}, expected ${ready.pid}`);
    if (!String(r.metrics_address).endsWith(`:${ready.metrics_port}`)) {
      problems.push(`metrics_address ${JSON.stringify(r.metrics_address)} does not end with :${ready.metrics_port}`);
    }
    if (r.health !== 'SERVING') problems.push(`health is ${JSON.stringify(r.health)}, expected "SERVING"`);
    if (problems.length) {
      throw new CheckFailure(svc.id, 'GetInfo', `${problems.join('; ')}; reply: ` +
        JSON.stringify({ ...r, config_yaml: `(${String(r.config_yaml).length} chars)` }));
    }
    ok(svc.id, `cell.admin.v1.Admin/GetInfo by name: service=${r.service} grpc_address=${r.grpc_address} ` +
      `version=${r.version} pid=${r.pid}`);

    // (d) RPCs of the service's own API, not built yet, by name: UNIMPLEMENTED.
    for (const full of svc.unimplemented) {
      const [apiName, method] = full.split('/');
      let api;
      try {
        api = await reflectedClient(refl, address, apiName);
      } catch (e) {
        throw new CheckFailure(svc.id, 'unimplemented RPC', e.message);
      }
      clients.push(api);
      let call;
      try {
        call = await callByName(api, apiName, method, {});
      } catch (e) {
        throw new CheckFailure(svc.id, 'unimplemented RPC', e.message);
      }
      if (!call.error) {
        throw new CheckFailure(svc.id, 'unimplemented RPC', `${full} answered OK ` +
          `(${JSON.stringify(call.response).slice(0, 300)}); if it is built now, update this test's ` +
          `table with an RPC that is still UNIMPLEMENTED`);
      }
      if (call.error.code !== GRPC_UNIMPLEMENTED) {
        throw new CheckFailure(svc.id, 'unimplemented RPC', `${full} answered ` +
          `${statusName(call.error.code)} (${call.error.code}) ${JSON.stringify(call.error.details)}, ` +
          `expected UNIMPLEMENTED (12)`);
      }
      ok(svc.id, `${full} by name is UNIMPLEMENTED (12) ${JSON.stringify(call.error.details)}`);
    }

    // (d') Real calls of built RPCs, by name, answer the expected code.
    for (const c of svc.calls || []) {
      const [apiName, method] = c.rpc.split('/');
      let api;
      try {
        api = await reflectedClient(refl, address, apiName);
      } catch (e) {
        throw new CheckFailure(svc.id, 'call', e.message);
      }
      clients.push(api);
      let call;
      try {
        call = await callByName(api, apiName, method, c.request);
      } catch (e) {
        throw new CheckFailure(svc.id, 'call', e.message);
      }
      const code = call.error ? statusName(call.error.code) : 'OK';
      const details = call.error ? String(call.error.details) : '';
      if (code !== c.code) {
        throw new CheckFailure(svc.id, 'call', `${c.rpc} answered ${code} ${JSON.stringify(details)}, ` +
          `expected ${c.code}`);
      }
      if (c.details && !details.includes(c.details)) {
        throw new CheckFailure(svc.id, 'call', `${c.rpc} answered ${code} with ` +
          `${JSON.stringify(details)}, expected it to contain ${JSON.stringify(c.details)}`);
      }
      ok(svc.id, `${c.rpc} by name answers ${code}${details ? ` ${JSON.stringify(details)}` : ''}`);
    }

    // (e) /metrics counts the calls just made.
    let scraped;
    try {
      scraped = await scrape(ready.metrics_address);
    } catch (e) {
      throw new CheckFailure(svc.id, 'metrics', e.message);
    }
    checkMetrics(svc, scraped.body, scraped.url, 1, svc.unimplemented);
  } finally {
    for (const c of clients) c.close();
    // The reflection client keeps its grpc-js client in a field the library does not expose.
    if (refl.client && typeof refl.client.close === 'function') refl.client.close();
  }
}

// ---------------------------------------------------------------------------------------------

async function shutdownAll() {
  const t0 = Date.now();
  for (const c of children.values()) {
    if (c.exited) {
      throw new CheckFailure(c.id, 'alive until SIGTERM', `${describeExit(c)} before the test ` +
        `sent SIGTERM`);
    }
  }
  killAll('SIGTERM');
  const all = Promise.all([...children.values()].map((c) => c.exitPromise));
  await within(EXIT_TIMEOUT_MS, all, 'timeout').catch(() => {});
  for (const svc of SERVICES) {
    const c = children.get(svc.id);
    if (!c.exited) {
      throw new CheckFailure(svc.id, 'SIGTERM', `still running ${EXIT_TIMEOUT_MS / 1000} s after SIGTERM`);
    }
    if (c.exitCode !== 0) {
      throw new CheckFailure(svc.id, 'SIGTERM', `${describeExit(c)} after SIGTERM, expected code 0`);
    }
  }
  const ms = Date.now() - t0;
  for (const svc of SERVICES) ok(svc.id, `SIGTERM: exited with code 0 (all seven within ${ms} ms)`);
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  keepTmp = opts.keepTmp;
  for (const svc of SERVICES) {
    const exe = path.join(opts.binDir, svc.bin);
    try {
      fs.accessSync(exe, fs.constants.X_OK);
    } catch (_) {
      throw new CheckFailure(svc.id, 'binary', `${exe} does not exist or is not executable (--bin-dir ${opts.binDir})`);
    }
    const config = path.join(opts.configDir, `${svc.id}.yaml`);
    if (!fs.existsSync(config)) {
      throw new CheckFailure(svc.id, 'config', `${config} does not exist (--config-dir ${opts.configDir})`);
    }
  }
  tmpDir = fs.mkdtempSync(path.join(os.tmpdir(), 'cell-integration-'));

  // Start in dependency order; a service's dependencies are pointed at the instances already up.
  const started = new Map();
  for (const svc of SERVICES) {
    startService(svc, opts, started);
    const { ready, ms } = await waitReady(svc);
    checkReadyFile(svc, ready);
    started.set(svc.id, ready);
    ok(svc.id, `ready in ${ms} ms: grpc ${ready.grpc_address}, metrics ${ready.metrics_address}, pid ${ready.pid}`);
  }

  for (const svc of SERVICES) {
    await checkService(svc, started.get(svc.id));
  }

  await shutdownAll();

  finished = true;
  if (!keepTmp) fs.rmSync(tmpDir, { recursive: true, force: true });
  else process.stdout.write(`# temp dir kept: ${tmpDir}\n`);
  process.stdout.write(`${passed} passed, 0 failed\n`);
  process.exit(0);
}

main().catch(fail);
