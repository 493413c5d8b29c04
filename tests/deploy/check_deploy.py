#!/usr/bin/env python3
"""Checks docker/ and deploy/kubernetes/ against the built binaries, without a container engine.

    check_deploy.py --root REPO --isocorrd build/server/isocorrd --isocorr build/client/isocorr

- Dockerfile: every file the build stage copies or runs exists in the build context (and is not
  excluded by .dockerignore); the runtime stage installs exactly the Debian packages of the shared
  libraries `ldd` reports for the binaries (isocorrd, isocorr and the isocorr-remote beside it); it runs as a non-root user, the data directory is a
  volume and the ports are exposed; ENTRYPOINT + CMD parse (isocorrd --check-flags); the health
  check's command parses and asks a server.
- compose.yaml, compose.cluster.yaml: the build points at the Dockerfile; every daemon's command
  parses, with a named volume and a server id of its own; the one-shot client's command really
  runs, against a local daemon.
- Kubernetes: the StatefulSet's args parse; probes are gRPC probes on the gRPC port; the grace
  period covers the daemon's drain; requests, limits and a volume claim are set, the memory limit
  covers workers x per-job limit + cache; the headless Service selects the pods; kustomization
  lists files that exist.
Prints one line per check; exits 1 on the first failure.
"""

import argparse
import fnmatch
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time

import yaml


def fail(msg):
    print(f'check_deploy: FAIL: {msg}', file=sys.stderr)
    sys.exit(1)


def ok(msg):
    print(f'ok: {msg}')


def dockerfile_instructions(path):
    """(stage index, instruction, argument text) with line continuations joined."""
    out, stage, pending = [], -1, ''
    for raw in open(path):
        line = raw.rstrip('\n')
        if not pending and (not line.strip() or line.lstrip().startswith('#')):
            continue
        if line.rstrip().endswith('\\'):
            pending += line.rstrip()[:-1] + ' '
            continue
        line = pending + line
        pending = ''
        word, _, rest = line.strip().partition(' ')
        word = word.upper()
        if word == 'FROM':
            stage += 1
        out.append((stage, word, rest.strip()))
    return out


def exec_form(text):
    text = text.strip()
    if text.startswith('['):
        return json.loads(text)
    return shlex.split(text)


def ignored(rel, patterns):
    return any(fnmatch.fnmatch(rel, p) or rel.split('/')[0] == p or fnmatch.fnmatch(rel.split('/')[0], p)
               for p in patterns)


def packages_of_libraries(binaries):
    libs = set()
    for b in binaries:
        out = subprocess.run(['ldd', b], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            m = re.search(r'=>\s+(\S+)', line)
            if m and m.group(1) != 'not':
                libs.add(m.group(1))
            elif line.strip().startswith('/'):
                libs.add(line.split()[0])  # the dynamic loader
    # One dpkg query for every path (each call reads the whole file list: ~0.2 s).
    candidates = sorted(libs | {os.path.realpath(l) for l in libs})
    r = subprocess.run(['dpkg', '-S'] + candidates, capture_output=True, text=True)
    owner = {}
    for line in r.stdout.splitlines():
        pkg, _, path = line.partition(': ')
        owner[path.strip()] = pkg.split(':')[0].strip()
    packages = set()
    for lib in sorted(libs):
        found = owner.get(lib) or owner.get(os.path.realpath(lib))
        if not found:
            fail(f'{lib} (needed by the binaries) belongs to no Debian package: it cannot be installed in the image')
        packages.add(found)
    return packages


def run_ok(cmd, what, env=None, expect=(0,)):
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode not in expect:
        fail(f'{what}: `{" ".join(cmd)}` exited {r.returncode}: {r.stderr.strip()[-400:]}')
    return r


def flags_of(args):
    """--name=value / --name value pairs of an isocorrd command line."""
    flags, i = {}, 0
    while i < len(args):
        a = args[i]
        if a.startswith('--') and '=' in a:
            k, v = a[2:].split('=', 1)
            flags[k] = v
        elif a.startswith('--') and i + 1 < len(args) and not args[i + 1].startswith('--'):
            flags[a[2:]] = args[i + 1]
            i += 1
        i += 1
    return flags


def check_dockerfile(root, isocorrd, isocorr):
    path = os.path.join(root, 'docker', 'Dockerfile')
    ins = dockerfile_instructions(path)
    patterns = [l.strip() for l in open(os.path.join(root, '.dockerignore')) if l.strip() and not l.startswith('#')]
    stages = max(s for s, _, _ in ins) + 1
    if stages < 2:
        fail('the Dockerfile needs a build stage and a runtime stage')
    runtime = stages - 1
    for stage, word, rest in ins:
        if word == 'COPY' and '--from=' not in rest:
            parts = exec_form(rest)
            for src in parts[:-1]:
                if src == '.':
                    continue
                if not os.path.exists(os.path.join(root, src)):
                    fail(f'COPY {src}: no such file in the build context')
                if ignored(src, patterns):
                    fail(f'COPY {src}: excluded by .dockerignore')
        if word == 'RUN':
            for script in re.findall(r'(scripts/[\w./-]+\.sh)', rest):
                if not os.path.exists(os.path.join(root, script)):
                    fail(f'RUN {script}: no such file')
    ok('every file the Dockerfile copies or runs exists in the build context')
    build_run = ' '.join(r for s, w, r in ins if s == 0 and w == 'RUN')
    if 'scripts/setup.sh' not in build_run or 'cmake -S . -B' not in build_run:
        fail('the build stage must install with scripts/setup.sh and build with CMake')
    if '--target isocorrd isocorr' not in build_run:
        fail('the build stage must build the isocorrd and isocorr targets')
    ok('the build stage uses scripts/setup.sh and CMake')

    installed = set()
    for stage, word, rest in ins:
        if stage == runtime and word == 'RUN' and 'apt-get install' in rest:
            after = rest.split('apt-get install', 1)[1].split('&&')[0]
            installed |= {w for w in after.split() if not w.startswith('-')}
    # A sanitizer build (scripts/sanitize.sh) links the sanitizer runtimes; the image is a Release build.
    # isocorr hands remote command lines (the health check's among them) to isocorr-remote beside it.
    remote = os.path.join(os.path.dirname(isocorr), 'isocorr-remote')
    needed = {p for p in packages_of_libraries([isocorrd, isocorr, remote])
              if not re.fullmatch(r'lib(a|ub|t|l)san\d*', p)}
    if installed != needed:
        fail(f'runtime packages differ from what ldd reports: missing {sorted(needed - installed)}, '
             f'not needed {sorted(installed - needed)}')
    ok(f'the runtime stage installs exactly the {len(needed)} packages of the binaries\' libraries')

    runtime_ins = [(w, r) for s, w, r in ins if s == runtime]
    user = [r for w, r in runtime_ins if w == 'USER']
    if not user or user[-1].split(':')[0] in ('root', '0'):
        fail('the runtime stage must run as a non-root user')
    copied = ' '.join(r for w, r in runtime_ins if w == 'COPY')
    if any(f'/out/{b} ' not in copied for b in ('isocorrd', 'isocorr', 'isocorr-remote')):
        fail('the runtime stage must copy isocorrd, isocorr and isocorr-remote from the build stage')
    entry = exec_form(next(r for w, r in runtime_ins if w == 'ENTRYPOINT'))
    cmd = exec_form(next(r for w, r in runtime_ins if w == 'CMD'))
    if entry != ['isocorrd']:
        fail(f'ENTRYPOINT should be isocorrd, is {entry}')
    run_ok([isocorrd] + cmd + ['--check-flags'], 'ENTRYPOINT + CMD')
    flags = flags_of(cmd)
    volumes = ' '.join(r for w, r in runtime_ins if w == 'VOLUME')
    if flags.get('data-dir') not in volumes:
        fail(f'the data directory {flags.get("data-dir")} is not a VOLUME')
    exposed = ' '.join(r for w, r in runtime_ins if w == 'EXPOSE').split()
    for flag in ('listen', 'metrics-listen'):
        port = flags.get(flag, '').rsplit(':', 1)[-1]
        if port not in exposed:
            fail(f'--{flag} port {port} is not EXPOSEd')
    ok('non-root user, data volume, exposed ports; ENTRYPOINT + CMD parse')
    health = next(r for w, r in runtime_ins if w == 'HEALTHCHECK')
    probe = exec_form(health.split('CMD', 1)[1])
    if probe[0] != 'isocorr' or 'health' not in probe:
        fail('the health check must ask the gRPC health service with `isocorr health`')
    # Nothing listens there: the client must parse its flags and report the server unreachable (5).
    run_ok([isocorr] + probe[1:], 'HEALTHCHECK', expect=(0, 5))
    ok('the health check command parses and asks the server')
    return flags


def start_daemon(isocorrd, workdir):
    port_file = os.path.join(workdir, 'port')
    log = open(os.path.join(workdir, 'daemon.log'), 'w')
    p = subprocess.Popen([isocorrd, '--listen', '127.0.0.1:0', '--port-file', port_file, '--data-dir',
                          os.path.join(workdir, 'data'), '--grace-seconds', '1'], stderr=log)
    for _ in range(400):
        if os.path.exists(port_file) and open(port_file).read().strip():
            return p, int(open(port_file).read())
        if p.poll() is not None:
            fail('the daemon for the compose client did not start')
        time.sleep(0.025)
    fail('the daemon for the compose client did not write its port')


def check_compose(root, isocorrd, isocorr, name):
    path = os.path.join(root, 'docker', name)
    doc = yaml.safe_load(open(path))  # (anchors and merge keys resolved)
    services = doc['services']
    daemons = {n: s for n, s in services.items() if s.get('image') and 'command' in s and 'entrypoint' not in s}
    if not daemons:
        fail(f'{name}: no daemon service')
    built = [s for s in daemons.values() if 'build' in s]
    if not built:
        fail(f'{name}: no service builds the image')
    build = built[0]['build']
    dockerfile = os.path.normpath(os.path.join(os.path.dirname(path), build['context'], build['dockerfile']))
    if dockerfile != os.path.join(root, 'docker', 'Dockerfile'):
        fail(f'{name} builds {dockerfile}, not docker/Dockerfile')
    ids, volumes = set(), set()
    for n, d in daemons.items():
        run_ok([isocorrd] + d['command'] + ['--check-flags'], f'{name}: {n} command')
        flags = flags_of(d['command'])
        named = [v.split(':')[0] for v in d.get('volumes', [])
                 if v.endswith(':' + flags['data-dir']) and v.split(':')[0] in doc['volumes']]
        if not named:
            fail(f'{name}: {n} keeps {flags["data-dir"]} on no named volume')
        if named[0] in volumes:
            fail(f'{name}: two daemons share the volume {named[0]}')
        volumes.add(named[0])
        sid = flags.get('server-id', 'local')
        if sid in ids:
            fail(f'{name}: two daemons have the server id {sid}: their job ids would collide')
        ids.add(sid)
    ok(f'{name}: image built from docker/Dockerfile, {len(daemons)} daemon command(s) parse, '
       'own volumes and server ids')
    client = next(s for s in services.values() if 'entrypoint' in s)
    script = client['command'][0] if isinstance(client['command'], list) else client['command']
    with tempfile.TemporaryDirectory() as work:
        p, port = start_daemon(isocorrd, work)
        try:
            bindir = os.path.join(work, 'bin')
            os.makedirs(bindir)
            os.symlink(os.path.abspath(isocorr), os.path.join(bindir, 'isocorr'))
            local = script.replace('/tmp/', work + '/')
            for n in daemons:
                local = local.replace(f'{n}:50051', f'127.0.0.1:{port}')
            env = dict(os.environ, PATH=bindir + os.pathsep + os.environ['PATH'])
            r = subprocess.run(client['entrypoint'] + [local], capture_output=True, text=True, env=env)
            if r.returncode != 0:
                fail(f'{name}: client command failed ({r.returncode}): {r.stderr.strip()[-400:]}')
        finally:
            p.terminate()
            p.wait()
    ok(f'{name}: the one-shot client command matches two shapes on a real daemon')


def memory_bytes(q):
    units = {'Ki': 2**10, 'Mi': 2**20, 'Gi': 2**30, 'Ti': 2**40, 'K': 1e3, 'M': 1e6, 'G': 1e9}
    for u, f in units.items():
        if str(q).endswith(u):
            return float(str(q)[:-len(u)]) * f
    return float(q)


def check_kubernetes(root, isocorrd):
    base = os.path.join(root, 'deploy', 'kubernetes')
    kust = yaml.safe_load(open(os.path.join(base, 'kustomization.yaml')))
    docs = []
    for res in kust['resources']:
        if not os.path.exists(os.path.join(base, res)):
            fail(f'kustomization lists {res}, which does not exist')
        docs += [d for d in yaml.safe_load_all(open(os.path.join(base, res))) if d]
    sts = next(d for d in docs if d['kind'] == 'StatefulSet')
    svc = next(d for d in docs if d['kind'] == 'Service' and d['metadata']['name'] == sts['spec']['serviceName'])
    if svc['spec'].get('clusterIP') != 'None':
        fail('the StatefulSet\'s Service must be headless (clusterIP: None)')
    labels = sts['spec']['template']['metadata']['labels']
    if any(labels.get(k) != v for k, v in svc['spec']['selector'].items()):
        fail('the Service does not select the StatefulSet\'s pods')
    pod = sts['spec']['template']['spec']
    c = pod['containers'][0]
    args = [a.replace('$(POD_NAME)', sts['metadata']['name'] + '-0') for a in c['args']]
    run_ok([isocorrd] + args + ['--check-flags'], 'StatefulSet args')
    flags = flags_of(args)
    grpc_port = int(flags['listen'].rsplit(':', 1)[1])
    ports = {p['name']: p['containerPort'] for p in c['ports']}
    if ports.get('grpc') != grpc_port or ports.get('metrics') != int(flags['metrics-listen'].rsplit(':', 1)[1]):
        fail('container ports do not match --listen / --metrics-listen')
    for probe in ('startupProbe', 'readinessProbe', 'livenessProbe'):
        if c.get(probe, {}).get('grpc', {}).get('port') != grpc_port:
            fail(f'{probe} must be a gRPC probe on port {grpc_port}')
    if pod['terminationGracePeriodSeconds'] < float(flags['grace-seconds']) + 5:
        fail('terminationGracePeriodSeconds must cover --grace-seconds plus the call shutdown')
    limits, requests = c['resources']['limits'], c['resources']['requests']
    if not limits.get('memory') or not requests.get('memory') or not limits.get('cpu'):
        fail('requests and limits (cpu, memory) must be set')
    need = int(flags['workers']) * int(flags['max-job-memory-mb']) * 2**20 + int(flags['cache-mb']) * 2**20
    if memory_bytes(limits['memory']) < need:
        fail(f'memory limit {limits["memory"]} is below workers x per-job limit + cache ({need / 2**30:.1f} GiB)')
    mounts = {m['name']: m['mountPath'] for m in c['volumeMounts']}
    claims = {t['metadata']['name'] for t in sts['spec']['volumeClaimTemplates']}
    if not any(mounts.get(n) == flags['data-dir'] for n in claims):
        fail('the data directory must be on a volumeClaimTemplate')
    if not pod.get('securityContext', {}).get('runAsNonRoot'):
        fail('pods must run as non-root')
    if flags.get('server-id') != sts['metadata']['name'] + '-0':
        fail('--server-id must be the pod name ($(POD_NAME)) so that job ids name their pod')
    ok('Kubernetes: StatefulSet args parse, gRPC probes, grace period, resources, volume claims, headless Service')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--root', required=True)
    ap.add_argument('--isocorrd', required=True)
    ap.add_argument('--isocorr', required=True)
    a = ap.parse_args()
    root = os.path.abspath(a.root)
    check_dockerfile(root, a.isocorrd, a.isocorr)
    check_compose(root, a.isocorrd, a.isocorr, 'compose.yaml')
    check_compose(root, a.isocorrd, a.isocorr, 'compose.cluster.yaml')
    check_kubernetes(root, a.isocorrd)
    print('check_deploy: all checks passed')


if __name__ == '__main__':
    main()
