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
- compose.shared.yaml (the shared queue): the daemons take the database URI from the environment
  (never a command line), it names the PostgreSQL service of the file with its user and database,
  they wait for its health check; the client uses one address; its command really runs, against
  two daemons on one real database when $ISOCORR_TEST_DATABASE is set (else on one SQLite daemon).
- Kubernetes: the StatefulSet's args parse; probes are gRPC probes on the gRPC port; the grace
  period covers the daemon's drain; requests, limits and a volume claim are set, the memory limit
  covers workers x per-job limit + cache; the headless Service selects the pods; kustomization
  lists files that exist.
- Kubernetes, shared-queue/ and postgres/: the Deployment's args parse with the URI from the
  Secret its env names (never in args), the same pod checks, the data directory on an emptyDir;
  the ClusterIP Service (one address) selects its pods; the example PostgreSQL StatefulSet takes
  its password from a Secret, and its Service, port, user and database are the ones of the URI the
  kustomization documents; max_connections covers the daemons' pools.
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
    """Docker's rule: the last pattern that matches decides, and `!PATTERN` lets a file back in."""
    excluded = False
    for p in patterns:
        keep = p.startswith('!')
        p = p[1:] if keep else p
        if fnmatch.fnmatch(rel, p) or rel.split('/')[0] == p or fnmatch.fnmatch(rel.split('/')[0], p):
            excluded = not keep
    return excluded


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


def start_daemon(isocorrd, workdir, database=None):
    os.makedirs(workdir, exist_ok=True)
    port_file = os.path.join(workdir, 'port')
    log = open(os.path.join(workdir, 'daemon.log'), 'w')
    env = dict(os.environ, ISOCORR_DATABASE=database) if database else None
    p = subprocess.Popen([isocorrd, '--listen', '127.0.0.1:0', '--port-file', port_file, '--data-dir',
                          os.path.join(workdir, 'data'), '--grace-seconds', '1'], stderr=log, env=env)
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
    daemons = {n: s for n, s in services.items()
               if str(s.get('image', '')).startswith('isocorr') and 'command' in s and 'entrypoint' not in s}
    if not daemons:
        fail(f'{name}: no daemon service')
    built = [s for s in daemons.values() if 'build' in s]
    if not built:
        fail(f'{name}: no service builds the image')
    build = built[0]['build']
    dockerfile = os.path.normpath(os.path.join(os.path.dirname(path), build['context'], build['dockerfile']))
    if dockerfile != os.path.join(root, 'docker', 'Dockerfile'):
        fail(f'{name} builds {dockerfile}, not docker/Dockerfile')
    if any('ISOCORR_DATABASE' in d.get('environment', {}) for d in daemons.values()):
        return check_shared_compose(root, isocorrd, isocorr, name, doc, daemons)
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


def compose_value(text):
    """A compose value with its ${VAR:?message} / ${VAR} substitutions given a placeholder."""
    return re.sub(r'\$\{(\w+)[^}]*\}', lambda m: f'{m.group(1).lower()}-placeholder', str(text))


def database_parts(uri):
    m = re.fullmatch(r'postgres(?:ql)?://([^:@/]+):([^@/]+)@([^:/]+):(\d+)/(\w+)', uri)
    if not m:
        fail(f'{uri!r} is not a postgresql://USER:PASSWORD@HOST:PORT/DB URI')
    return {'user': m.group(1), 'password': m.group(2), 'host': m.group(3), 'port': int(m.group(4)),
            'db': m.group(5)}


def fresh_database(base, name):
    """A new database on the server of $ISOCORR_TEST_DATABASE; its URI."""
    for sql in (f'DROP DATABASE IF EXISTS {name}', f'CREATE DATABASE {name}'):
        subprocess.run(['psql', base, '-At', '-c', sql], check=True, capture_output=True)
    return base[: base.rfind('/') + 1] + name


def check_shared_compose(root, isocorrd, isocorr, name, doc, daemons):
    services = doc['services']
    for n, d in daemons.items():
        if any(a == '--database' or a.startswith('--database=') for a in d['command']):
            fail(f'{name}: {n} has the database URI on its command line (its password would show in ps)')
        uri = compose_value(d['environment']['ISOCORR_DATABASE'])
        parts = database_parts(uri)
        db = services.get(parts['host'])
        if not db:
            fail(f'{name}: {n}\'s database host {parts["host"]} is no service of the file')
        env = {k: compose_value(v) for k, v in db.get('environment', {}).items()}
        if (env.get('POSTGRES_USER'), env.get('POSTGRES_DB'), env.get('POSTGRES_PASSWORD')) != \
                (parts['user'], parts['db'], parts['password']):
            fail(f'{name}: the URI\'s user, database or password are not those {parts["host"]} is given')
        if 'healthcheck' not in db or d.get('depends_on', {}).get(parts['host'], {}).get('condition') != \
                'service_healthy':
            fail(f'{name}: {n} must wait for {parts["host"]}\'s health check')
        run_ok([isocorrd] + d['command'] + ['--check-flags'], f'{name}: {n} command',
               env=dict(os.environ, ISOCORR_DATABASE=uri))
        if '--server-id' in ' '.join(d['command']):
            fail(f'{name}: {n} sets --server-id: replicas of one service share the database\'s')
    ok(f'{name}: daemons on the database service of the file, URI from the environment, commands parse')
    client = next(s for s in services.values() if 'entrypoint' in s)
    script = client['command'][0] if isinstance(client['command'], list) else client['command']
    servers = re.findall(r'--server\s+(\S+)', script)
    if servers != [f'{n}:50051' for n in daemons][:1] or ',' in servers[0]:
        fail(f'{name}: the client must use one address, the daemons\' service name: {servers}')
    base = os.environ.get('ISOCORR_TEST_DATABASE', '')
    with tempfile.TemporaryDirectory() as work:
        procs = []
        try:
            if base:
                uri = fresh_database(base, f'isocorr_compose{os.getpid()}')
                for i in range(2):
                    procs.append(start_daemon(isocorrd, os.path.join(work, f'd{i}'), database=uri))
                where = 'two daemons on one database'
            else:
                procs.append(start_daemon(isocorrd, work))
                where = 'one SQLite daemon ($ISOCORR_TEST_DATABASE unset)'
            bindir = os.path.join(work, 'bin')
            os.makedirs(bindir)
            os.symlink(os.path.abspath(isocorr), os.path.join(bindir, 'isocorr'))
            local = script.replace('/tmp/', work + '/')
            for n in daemons:
                local = local.replace(f'{n}:50051', f'127.0.0.1:{procs[0][1]}')
            env = dict(os.environ, PATH=bindir + os.pathsep + os.environ['PATH'])
            r = subprocess.run(client['entrypoint'] + [local], capture_output=True, text=True, env=env)
            if r.returncode != 0:
                fail(f'{name}: client command failed ({r.returncode}): {r.stderr.strip()[-400:]}')
        finally:
            for p, _ in procs:
                p.terminate()
                p.wait()
            if base:
                subprocess.run(['psql', base, '-At', '-c', f'DROP DATABASE IF EXISTS isocorr_compose{os.getpid()}'],
                               capture_output=True)
    ok(f'{name}: the one-shot client command matches two shapes through one address ({where})')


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
    flags = check_pod(isocorrd, 'StatefulSet', pod, args)
    mounts = {m['name']: m['mountPath'] for m in c['volumeMounts']}
    claims = {t['metadata']['name'] for t in sts['spec']['volumeClaimTemplates']}
    if not any(mounts.get(n) == flags['data-dir'] for n in claims):
        fail('the data directory must be on a volumeClaimTemplate')
    if flags.get('server-id') != sts['metadata']['name'] + '-0':
        fail('--server-id must be the pod name ($(POD_NAME)) so that job ids name their pod')
    ok('Kubernetes: StatefulSet args parse, gRPC probes, grace period, resources, volume claims, headless Service')


def check_pod(isocorrd, what, pod, args, env=None):
    """The checks every daemon pod passes: args parse, ports, gRPC probes, grace period, resources,
    non-root. Returns the flags."""
    c = pod['containers'][0]
    run_ok([isocorrd] + args + ['--check-flags'], f'{what} args', env=env)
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
    if not pod.get('securityContext', {}).get('runAsNonRoot'):
        fail('pods must run as non-root')
    return flags


def kustomized(base):
    """The documents of a kustomization's resources (each file must exist)."""
    kust = yaml.safe_load(open(os.path.join(base, 'kustomization.yaml')))
    docs = []
    for res in kust['resources']:
        if not os.path.exists(os.path.join(base, res)):
            fail(f'{base}/kustomization.yaml lists {res}, which does not exist')
        docs += [d for d in yaml.safe_load_all(open(os.path.join(base, res))) if d]
    return docs


def env_from_secret(container, name):
    for e in container.get('env', []):
        if e['name'] == name:
            ref = e.get('valueFrom', {}).get('secretKeyRef')
            if not ref:
                fail(f'{container["name"]}: {name} must come from a Secret (secretKeyRef)')
            return ref
    fail(f'{container["name"]}: no {name} in its env')


def check_kubernetes_shared(root, isocorrd):
    base = os.path.join(root, 'deploy', 'kubernetes', 'shared-queue')
    docs = kustomized(base)
    dep = next(d for d in docs if d['kind'] == 'Deployment')
    svc = next(d for d in docs if d['kind'] == 'Service')
    if svc['spec'].get('type', 'ClusterIP') != 'ClusterIP' or svc['spec'].get('clusterIP') == 'None':
        fail('the shared queue\'s Service must be a ClusterIP Service (one address), not headless')
    labels = dep['spec']['template']['metadata']['labels']
    if any(labels.get(k) != v for k, v in svc['spec']['selector'].items()):
        fail('the shared queue\'s Service does not select the Deployment\'s pods')
    pod = dep['spec']['template']['spec']
    c = pod['containers'][0]
    if any(a.startswith('--database') for a in c['args']):
        fail('the database URI must not be in the Deployment\'s args (its password would show)')
    ref = env_from_secret(c, 'ISOCORR_DATABASE')
    # The URI the kustomization documents for `kubectl create secret generic NAME --from-literal=KEY=URI`.
    kust_text = open(os.path.join(base, 'kustomization.yaml')).read()
    m = re.search(r'create secret generic (\S+).*?--from-literal=(\w+)=\'([^\']+)\'', kust_text, re.S)
    if not m or (m.group(1), m.group(2)) != (ref['name'], ref['key']):
        fail(f'the kustomization must document the Secret {ref["name"]} (key {ref["key"]}) the Deployment reads')
    uri = m.group(3)
    flags = check_pod(isocorrd, 'Deployment', pod, c['args'], env=dict(os.environ, ISOCORR_DATABASE=uri))
    if 'server-id' in flags:
        fail('the Deployment must not set --server-id: replicas of one service share the database\'s')
    svc_ports = {p['name']: p['port'] for p in svc['spec']['ports']}
    if svc_ports.get('grpc') != int(flags['listen'].rsplit(':', 1)[1]):
        fail('the shared queue\'s Service must expose the gRPC port as `grpc`')
    volumes = {v['name']: v for v in pod.get('volumes', [])}
    mounts = {m['name']: m['mountPath'] for m in c['volumeMounts']}
    if not any(p == flags['data-dir'] and 'emptyDir' in volumes.get(n, {}) for n, p in mounts.items()):
        fail('the Deployment\'s data directory must be an emptyDir (nothing in it outlives the pod)')
    ok('Kubernetes shared-queue: Deployment args parse with the URI from its Secret, gRPC probes, grace period, '
       'resources, emptyDir, ClusterIP Service')

    parts = database_parts(uri)
    pg_docs = kustomized(os.path.join(root, 'deploy', 'kubernetes', 'postgres'))
    pg = next(d for d in pg_docs if d['kind'] == 'StatefulSet')
    pg_svc = next((d for d in pg_docs if d['kind'] == 'Service' and d['metadata']['name'] == parts['host']), None)
    if not pg_svc or parts['port'] not in [p['port'] for p in pg_svc['spec']['ports']]:
        fail(f'the example PostgreSQL has no Service {parts["host"]} on port {parts["port"]} (the documented URI)')
    pg_labels = pg['spec']['template']['metadata']['labels']
    if any(pg_labels.get(k) != v for k, v in pg_svc['spec']['selector'].items()):
        fail('the PostgreSQL Service does not select its StatefulSet\'s pod')
    pc = pg['spec']['template']['spec']['containers'][0]
    env = {e['name']: e.get('value') for e in pc.get('env', [])}
    if (env.get('POSTGRES_USER'), env.get('POSTGRES_DB')) != (parts['user'], parts['db']):
        fail('the example PostgreSQL\'s user and database are not the documented URI\'s')
    env_from_secret(pc, 'POSTGRES_PASSWORD')
    if not pg['spec'].get('volumeClaimTemplates'):
        fail('the example PostgreSQL must keep its data on a volume claim')
    args = pc.get('args', [])
    max_conn = int(next((a.split('=', 1)[1] for a in args if a.startswith('max_connections=')), 100))
    need = dep['spec']['replicas'] * (int(flags['workers']) + 5)
    if max_conn < need:
        fail(f'max_connections {max_conn} is below the daemons\' {need} connections')
    ok(f'Kubernetes postgres: password from a Secret, Service, user and database of the documented URI, '
       f'max_connections {max_conn} >= {need}')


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
    check_compose(root, a.isocorrd, a.isocorr, 'compose.shared.yaml')
    check_kubernetes(root, a.isocorrd)
    check_kubernetes_shared(root, a.isocorrd)
    print('check_deploy: all checks passed')


if __name__ == '__main__':
    main()
