#!/usr/bin/env python3
"""The API contract against the real server: starts sim_world, request_server and one robot_agent
per class on a test slot (with_test_slot gives the port and DDS domain), calls every operation
of docs/openapi.json with good and bad input, and checks each answer, errors included, against
the document: the status must be one it lists for the operation, the media type one it names,
the body valid under its schema (JSON Schema 2020-12, python3-jsonschema). Every operation must
have been called. Exits 0 when all holds, 1 with every mismatch listed otherwise.

  openapi_contract_test.py --bin DIR --data DIR --spec docs/openapi.json --port N --domain N --work DIR
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import time
import urllib.error
import urllib.request
import warnings

import jsonschema

# RefResolver is what Debian's python3-jsonschema (4.10) has; newer ones warn that it is going.
warnings.filterwarnings("ignore", category=DeprecationWarning, module=__name__)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--spec", required=True)
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--domain", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()

    spec = json.load(open(a.spec))
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    fleet = json.load(open(os.path.join(a.data, "config", "fleet-er-ua.json")))
    for c in fleet["classes"]:
        c["robots"] = 1
    fleet_file = os.path.join(a.work, "fleet.json")
    json.dump(fleet, open(fleet_file, "w"))
    tokens = os.path.join(a.work, "tokens.db")
    exe = lambda name: os.path.join(a.bin, name)

    def token(role, name):
        return subprocess.run([exe("request_server"), "token", "add", "--tokens", tokens, "--role", role, "--name", name],
                              check=True, capture_output=True, text=True).stdout.strip()

    operator, device, viewer = token("operator", "op"), token("device", "ward3"), token("viewer", "wall")
    env = dict(os.environ, CYCLONEDDS_URI="file://" + os.path.join(a.data, "cyclonedds", "unicast.xml"))
    common = ["--fleet", fleet_file, "--domain", a.domain, "--insecure"]
    processes = []

    def start(name, argv):
        log = open(os.path.join(a.work, name + ".log"), "w")
        processes.append(subprocess.Popen([exe(argv[0])] + argv[1:], stdout=log, stderr=subprocess.STDOUT, env=env))

    start("sim_world", ["sim_world", "--rtf", "20"] + common)
    start("request_server", ["request_server", "--port", str(a.port), "--db", os.path.join(a.work, "q.db"),
                             "--tokens", tokens] + common)
    robots = [f"R{k}_0" for k in range(len(fleet["classes"]))]
    for r in robots:
        start(r, ["robot_agent", "--robot", r] + common)
    try:
        return check(spec, f"http://127.0.0.1:{a.port}", operator, device, viewer, len(robots))
    finally:
        for p in reversed(processes):
            p.terminate()
        for p in processes:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


class Answer:
    def __init__(self, status, headers, body):
        self.status, self.headers, self.body = status, headers, body

    def json(self):
        return json.loads(self.body)


def call(base, method, path, token=None, body=None, headers=None, raw=None, timeout=10, read=None):
    h = dict(headers or {})
    if token:
        h["Authorization"] = "Bearer " + token
    data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
    if body is not None and "Content-Type" not in h:
        h["Content-Type"] = "application/json"
    request = urllib.request.Request(base + path, data=data, method=method, headers=h)
    try:
        with urllib.request.urlopen(request, timeout=timeout) as r:
            return Answer(r.status, r.headers, read(r) if read else r.read())
    except urllib.error.HTTPError as e:
        return Answer(e.code, e.headers, e.read())


def read_events(until):
    """Reads an event stream's lines until `until(events)` says enough."""
    def reader(response):
        events, current, text = [], {}, b""
        for line in response:
            text += line
            line = line.decode().rstrip("\n")
            if line == "":
                if current:
                    events.append(current)
                current = {}
                if until(events):
                    break
            elif not line.startswith(":"):
                field, _, value = line.partition(": ")
                current[field] = current.get(field, "") + value
        return json.dumps(events).encode()
    return reader


def check(spec, base, operator, device, viewer, robot_count):
    schemas = jsonschema.RefResolver.from_schema(spec)
    problems, called = [], set()

    def response_spec(template, method, status):
        operation = spec["paths"][template][method.lower()]
        responses = operation["responses"]
        r = responses.get(str(status))
        if r is None:
            return None
        if "$ref" in r:
            r = schemas.resolve(r["$ref"])[1]
        return r

    def validate(instance, schema, what):
        try:
            jsonschema.Draft202012Validator(schema, resolver=schemas).validate(instance)
        except jsonschema.ValidationError as e:
            problems.append(f"{what}: {e.message} at {list(e.absolute_path)}")

    def expect(template, method, answer, status=None, what=""):
        label = f"{method} {template} {what}".strip()
        called.add((template, method.lower()))
        if status is not None and answer.status != status:
            problems.append(f"{label}: answered {answer.status}, the test expected {status}: {answer.body[:200]!r}")
        r = response_spec(template, method, answer.status)
        if r is None:
            problems.append(f"{label}: status {answer.status} is not in the contract")
            return answer
        media = (answer.headers.get("Content-Type") or "").split(";")[0].strip()
        content = r.get("content", {})
        if content and media not in content:
            problems.append(f"{label}: media type {media!r}, the contract says {sorted(content)}")
            return answer
        schema = content.get(media, {}).get("schema")
        if schema is None:
            return answer
        if media == "application/json":
            validate(answer.json(), schema, label)
        elif media == "application/x-ndjson":
            for line in answer.body.decode().splitlines():
                validate(json.loads(line), schema, label + " (a line)")
        return answer

    # The fleet first: every robot alive and seeing all.
    deadline = time.monotonic() + 120
    while True:
        try:
            h = call(base, "GET", "/healthz")
            if h.status == 200 and h.json()["robots_alive"] == robot_count and \
               h.json()["robots_seeing_all"] == robot_count:
                break
        except OSError:
            pass
        if time.monotonic() > deadline:
            print("the fleet did not come up in 120 s", file=sys.stderr)
            return 1
        time.sleep(0.2)

    expect("/healthz", "GET", call(base, "GET", "/healthz"), 200)
    expect("/healthz", "GET", call(base, "GET", "/healthz?x=1"), 400)
    served = expect("/api/v1/openapi.json", "GET", call(base, "GET", "/api/v1/openapi.json"), 200)
    if served.status == 200 and served.json() != spec:
        problems.append("/api/v1/openapi.json is not docs/openapi.json")
    expect("/api/v1/openapi.json", "GET", call(base, "GET", "/api/v1/openapi.json?v=2"), 400)

    now = call(base, "GET", "/healthz").json()["time_s"]
    good = {"pickup": "Pharmacy", "dropoff": "ICU", "type": "T1", "demand_kg": 2, "deadline": now + 900,
            "constraint": "soft"}
    R = "/api/v1/requests"
    first = expect(R, "POST", call(base, "POST", R, operator, good, {"Idempotency-Key": "contract-1"}), 201)
    expect(R, "POST", call(base, "POST", R, operator, good, {"Idempotency-Key": "contract-1"}), 201, "(replayed)")
    expect(R, "POST", call(base, "POST", R, operator, dict(good, demand_kg=3), {"Idempotency-Key": "contract-1"}),
           422, "(key reused)")
    expect(R, "POST", call(base, "POST", R, operator, dict(good, pickup="Nowhere", priority=1)), 400, "(fields)")
    expect(R, "POST", call(base, "POST", R, operator, dict(good, priority="stat")), 201, "(stat)")
    expect(R, "POST", call(base, "POST", R, operator, raw=b"{not json", headers={"Content-Type": "application/json"}),
           400, "(not JSON)")
    expect(R, "POST", call(base, "POST", R, operator, raw=b"x", headers={"Content-Type": "text/plain"}), 415)
    expect(R, "POST", call(base, "POST", R, operator, raw=b"{" + b" " * 70000 + b"}",
                           headers={"Content-Type": "application/json"}), 413)
    expect(R, "POST", call(base, "POST", R, None, good), 401)
    expect(R, "POST", call(base, "POST", R, "hmr_1_" + "0" * 40, good), 401, "(bad token)")
    expect(R, "POST", call(base, "POST", R, viewer, good), 403)
    mine = expect(R, "POST", call(base, "POST", R, device, good), 201, "(device)")
    expect(R, "GET", call(base, "GET", R, operator), 200)
    expect(R, "GET", call(base, "GET", R + "?status=pending&limit=5&offset=0", device), 200, "(device)")
    expect(R, "GET", call(base, "GET", R + "?status=lost", operator), 400)
    expect(R, "GET", call(base, "GET", R, None), 401)

    one = f"{R}/{first.json()['id']}"
    I = "/api/v1/requests/{id}"
    expect(I, "GET", call(base, "GET", one, operator), 200)
    expect(I, "GET", call(base, "GET", R + "/abc", operator), 400)
    expect(I, "GET", call(base, "GET", R + "/999999", operator), 404)
    expect(I, "GET", call(base, "GET", one, device), 403, "(another's)")
    expect(I, "GET", call(base, "GET", one, None), 401)
    expect(I, "DELETE", call(base, "DELETE", one, viewer), 403)
    expect(I, "DELETE", call(base, "DELETE", R + "/999999", operator), 404)
    expect(I, "DELETE", call(base, "DELETE", R + "/abc", operator), 400)
    expect(I, "DELETE", call(base, "DELETE", f"{R}/{mine.json()['id']}", device), 200, "(own)")
    expect(I, "DELETE", call(base, "DELETE", f"{R}/{mine.json()['id']}", device), 409, "(again)")
    expect(I, "DELETE", call(base, "DELETE", one, None), 401)

    # The first request through the live fleet: awarded and delivered.
    deadline = time.monotonic() + 120
    while call(base, "GET", one, operator).json()["status"] in ("pending", "in_progress"):
        if time.monotonic() > deadline:
            problems.append("the request was not resolved in 120 s")
            break
        time.sleep(0.3)
    expect(I, "GET", call(base, "GET", one, operator), 200, "(resolved)")

    for path, op in [("/api/v1/robots", "robots"), ("/api/v1/fleet", "fleet"), ("/api/v1/session", "session"),
                     ("/api/v1/map", "map"), ("/api/v1/map/grid", "grid")]:
        expect(path, "GET", call(base, "GET", path, device), 200)
        expect(path, "GET", call(base, "GET", path + "?x=1", device), 400)
        expect(path, "GET", call(base, "GET", path, None), 401)
    robots = call(base, "GET", "/api/v1/robots", operator).json()
    if len(robots) != robot_count:
        problems.append(f"/api/v1/robots has {len(robots)} robots, the fleet {robot_count}")

    T = "/api/v1/trace"
    expect(T, "GET", call(base, "GET", T + "?since=0&limit=1000", operator), 200)
    expect(T, "GET", call(base, "GET", T + "?limit=0", operator), 400)
    expect(T, "GET", call(base, "GET", T, device), 403)
    M = "/metrics"
    expect(M, "GET", call(base, "GET", M, viewer), 200)
    expect(M, "GET", call(base, "GET", M + "?x=1", viewer), 400)
    expect(M, "GET", call(base, "GET", M, device), 403)
    expect(M, "GET", call(base, "GET", M, None), 401)

    E = "/api/v1/events"
    stream = expect(E, "GET", call(base, "GET", E + "?since=0&interval_ms=100", operator,
                                   read=read_events(lambda ev: any(e.get("event") == "robots" for e in ev)
                                                    and any(e.get("event") == "trace" for e in ev))), 200)
    event_schemas = {"request": {"$ref": "#/components/schemas/Request"},
                     "trace": {"$ref": "#/components/schemas/TraceRecord"},
                     "robots": {"$ref": "#/components/schemas/Robots"},
                     "hello": {"type": "object", "required": ["seq", "time_s", "real_time_factor"]}}
    for e in json.loads(stream.body):
        if "event" in e:
            validate(json.loads(e["data"]), event_schemas[e["event"]], f"GET {E} event {e['event']}")
            if e["event"] == "trace" and e.get("id") != str(json.loads(e["data"])["seq"]):
                problems.append(f"GET {E}: a trace event's id {e.get('id')} is not its seq")
    expect(E, "GET", call(base, "GET", E, operator, headers={"Last-Event-ID": "x"}), 400)
    expect(E, "GET", call(base, "GET", E + "?interval_ms=5", operator), 400)
    expect(E, "GET", call(base, "GET", E, None), 401)

    for template, item in spec["paths"].items():
        for method in item:
            if method != "parameters" and (template, method) not in called:
                problems.append(f"{method.upper()} {template} is in the contract but was never called")
    for p in problems:
        print("contract: " + p, file=sys.stderr)
    print(f"{len(called)} operations called, {len(problems)} mismatches")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
