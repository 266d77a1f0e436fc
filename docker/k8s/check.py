"""Offline checks of the Kubernetes manifests in docker/k8s (run by check.sh).

No cluster is needed: the files must parse, hold the kinds a deployment needs, and agree with
the rest of the repository: the image and user of docker/compose.yaml and docker/Dockerfile,
the ports of docker/service.toml, the health endpoints of the README, the configuration and
robot files of docker/. Prints one line per check and `k8s checks: N passed, M failed`.
"""

import pathlib
import re
import shutil
import subprocess
import sys
import tomllib

import yaml

K8S = pathlib.Path(__file__).resolve().parent
DOCKER = K8S.parent
ROOT = DOCKER.parent

passed = 0
failed = 0


def check(name, ok, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print(f"ok   {name}")
    else:
        failed += 1
        print(f"FAIL {name}{': ' + str(detail) if detail else ''}")
    return ok


def load_all(path):
    try:
        return [d for d in yaml.safe_load_all(path.read_text()) if d is not None]
    except yaml.YAMLError as e:
        check(f"{path.name} parses", False, e)
        return []


# 1. Every file parses; every object names itself.
docs = {}
for path in sorted(K8S.glob("*.yaml")):
    items = load_all(path)
    check(f"{path.name}: parses ({len(items)} document(s))", bool(items))
    for d in items:
        named = isinstance(d, dict) and d.get("apiVersion") and d.get("kind") and (
            d.get("kind") == "Kustomization" or d.get("metadata", {}).get("name"))
        check(f"{path.name}: {d.get('kind')} has apiVersion, kind and name", named, d)
        docs.setdefault(path.name, []).append(d)


def one(kind, api, file=None, pred=lambda d: True):
    found = [d for f, ds in docs.items() if file in (None, f) for d in ds
             if d.get("kind") == kind and pred(d)]
    check(f"one {kind} ({api})", len(found) == 1 and found[0]["apiVersion"] == api,
          [(d["apiVersion"], d.get("metadata", {}).get("name")) for d in found])
    return found[0] if found else {}


kust = one("Kustomization", "kustomize.config.k8s.io/v1beta1", "kustomization.yaml")
listed = set(kust.get("resources", []))
expected = {p.name for p in K8S.glob("*.yaml")} - {"kustomization.yaml", "grpcroute.yaml"}
check("kustomization.yaml lists every manifest (grpcroute.yaml is optional)", listed == expected,
      f"listed {sorted(listed)}, files {sorted(expected)}")

deploy = one("Deployment", "apps/v1")
services = [d for ds in docs.values() for d in ds if d.get("kind") == "Service"]
hpa = one("HorizontalPodAutoscaler", "autoscaling/v2")
pdb = one("PodDisruptionBudget", "policy/v1")
cm = one("ConfigMap", "v1")
one("NetworkPolicy", "networking.k8s.io/v1")
one("GRPCRoute", "gateway.networking.k8s.io/v1")

# 2. The Deployment: image, user, ports, probes, resources, security.
compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
compose_image = compose["services"]["planner"]["image"]
dockerfile = (DOCKER / "Dockerfile").read_text()
service_toml = tomllib.loads((DOCKER / "service.toml").read_text())
readme = (ROOT / "README.md").read_text()

pod = deploy.get("spec", {}).get("template", {})
pod_labels = pod.get("metadata", {}).get("labels", {})
spec = pod.get("spec", {})
containers = spec.get("containers", [])
check("the Deployment has one container", len(containers) == 1)
c = containers[0] if containers else {}
check("the Deployment's selector matches its pod labels",
      deploy.get("spec", {}).get("selector", {}).get("matchLabels", {}).items() <= pod_labels.items())

image = c.get("image", "")
repo = image.rsplit(":", 1)[0]
kust_images = {i["name"]: i for i in kust.get("images", [])}
check(f"image {image} is compose's {compose_image}", image == compose_image)
check("kustomization.yaml's images entry names the image", repo in kust_images)
check("the image's tag in kustomization.yaml is compose's",
      kust_images.get(repo, {}).get("newTag") == compose_image.rsplit(":", 1)[-1])

user = re.search(r"^USER (\d+)", dockerfile, re.M)
uid = int(user.group(1)) if user else None
psc, csc = spec.get("securityContext", {}), c.get("securityContext", {})
check(f"runs as the Dockerfile's user {uid}, non-root",
      uid is not None and psc.get("runAsUser") == uid and csc.get("runAsUser") == uid
      and psc.get("runAsNonRoot") is True and csc.get("runAsNonRoot") is True)
check("read-only root file system, no privilege escalation, no capabilities",
      csc.get("readOnlyRootFilesystem") is True and csc.get("allowPrivilegeEscalation") is False
      and csc.get("capabilities", {}).get("drop") == ["ALL"])

ports = {p["name"]: p["containerPort"] for p in c.get("ports", [])}
http_port = int(service_toml["http"].rsplit(":", 1)[1])
grpc_port = int(service_toml["grpc"].rsplit(":", 1)[1])
exposed = {int(p) for p in re.search(r"^EXPOSE (.*)$", dockerfile, re.M).group(1).split()}
check(f"container ports http={ports.get('http')} grpc={ports.get('grpc')} are service.toml's "
      f"({http_port}, {grpc_port}) and the Dockerfile's EXPOSE {sorted(exposed)}",
      ports == {"http": http_port, "grpc": grpc_port} and exposed == {http_port, grpc_port})
check("service.toml listens on all interfaces (0.0.0.0)",
      service_toml["http"].startswith("0.0.0.0:") and service_toml["grpc"].startswith("0.0.0.0:"))


def port_number(p):
    return ports.get(p, p) if isinstance(p, str) else p


def readme_endpoint(path):
    return f"`GET {path}`" in readme


probes = {k: c.get(k, {}) for k in ("startupProbe", "readinessProbe", "livenessProbe")}
rp, lp, sp = probes["readinessProbe"], probes["livenessProbe"], probes["startupProbe"]
tls_on = "tls" in service_toml
scheme = "HTTPS" if tls_on else "HTTP"
check(f"readiness probe: GET /readyz on the HTTP port over {scheme} (the README's readiness endpoint)",
      rp.get("httpGet", {}).get("path") == "/readyz"
      and rp.get("httpGet", {}).get("scheme", "HTTP") == scheme
      and port_number(rp.get("httpGet", {}).get("port")) == http_port and readme_endpoint("/readyz"))
check(f"liveness probe: GET /healthz on the HTTP port over {scheme} (the README's liveness endpoint)",
      lp.get("httpGet", {}).get("path") == "/healthz"
      and lp.get("httpGet", {}).get("scheme", "HTTP") == scheme
      and port_number(lp.get("httpGet", {}).get("port")) == http_port and readme_endpoint("/healthz"))
if tls_on:
    check("startup probe: GET /healthz over HTTPS (kubelet's gRPC probe has no TLS)",
          sp.get("httpGet", {}).get("path") == "/healthz" and sp.get("httpGet", {}).get("scheme") == "HTTPS")
else:
    check("startup probe: native gRPC health on the gRPC port (README: grpc.health.v1)",
          port_number(sp.get("grpc", {}).get("port")) == grpc_port and "grpc.health.v1" in readme)
check("liveness is more patient than readiness",
      lp.get("periodSeconds", 10) * lp.get("failureThreshold", 3)
      > rp.get("periodSeconds", 10) * rp.get("failureThreshold", 3))
res = c.get("resources", {})
check("CPU and memory requests and limits (the HPA needs the CPU request)",
      all(res.get(k, {}).get(r) for k in ("requests", "limits") for r in ("cpu", "memory")))
drain = service_toml.get("shutdown", {})
grace = (drain.get("drain_delay_ms", 0) + drain.get("timeout_ms", 10000)) / 1000
check(f"terminationGracePeriodSeconds covers the drain ({grace:g} s)",
      spec.get("terminationGracePeriodSeconds", 30) > grace)

# 3. Configuration: the mounted files are docker/'s, where the args and robot_dir expect them.
args = c.get("args", [])
config_path = args[args.index("--config") + 1] if "--config" in args else None
mounts = {m["name"]: m["mountPath"] for m in c.get("volumeMounts", [])}
volumes = {v["name"]: v for v in spec.get("volumes", [])}
files = {}
for name, mount in mounts.items():
    source = volumes.get(name, {}).get("configMap", {})
    if source.get("name") == cm.get("metadata", {}).get("name"):
        for item in source.get("items", []):
            files[f"{mount.rstrip('/')}/{item['path']}"] = item["key"]
data = cm.get("data", {})
check(f"--config {config_path} is a mounted ConfigMap key", files.get(config_path) in data)
secret_files = [service_toml.get("tls", {}).get(k) for k in ("cert", "key", "client_ca")]
secret_files += [service_toml.get("auth", {}).get("tokens_file")]
secret_dirs = {str(pathlib.PurePosixPath(f).parent) for f in secret_files if f}
secret_mounts = {mount for name, mount in mounts.items() if "secret" in volumes.get(name, {})}
check(f"the TLS and token files of service.toml ({sorted(secret_dirs)}) are a mounted Secret",
      secret_dirs <= secret_mounts and "hexaslide-secrets" in readme, sorted(secret_mounts))
check("the ConfigMap's service.toml is docker/service.toml",
      data.get(files.get(config_path, "")) == (DOCKER / "service.toml").read_text())
robot_dir = str(pathlib.PurePosixPath(config_path or "/").parent / service_toml.get("robot_dir", ""))
for robot in sorted((DOCKER / "robots").glob("*.toml")):
    key = files.get(f"{robot_dir}/{robot.name}")
    check(f"robot file {robot.name} is mounted in robot_dir ({robot_dir}) and equals docker/robots/",
          key in data and data[key] == robot.read_text())
check("every ConfigMap key is mounted", set(data) == set(files.values()), sorted(set(data) - set(files.values())))

# 4. Services, HPA, PDB point at the pods and ports above.
check("two Services: one ClusterIP, one headless",
      sorted(s["spec"].get("clusterIP", "") == "None" for s in services) == [False, True])
for s in services:
    name = s["metadata"]["name"]
    check(f"Service {name} selects the Deployment's pods",
          s["spec"].get("selector") and s["spec"]["selector"].items() <= pod_labels.items())
    sp_ = {p["name"]: p for p in s["spec"].get("ports", [])}
    grpc_proto = "https" if tls_on else "kubernetes.io/h2c"
    check(f"Service {name}: grpc -> {grpc_port} ({grpc_proto}), http -> {http_port}",
          port_number(sp_.get("grpc", {}).get("targetPort")) == grpc_port
          and sp_.get("grpc", {}).get("appProtocol") == grpc_proto
          and port_number(sp_.get("http", {}).get("targetPort")) == http_port)
target = hpa.get("spec", {}).get("scaleTargetRef", {})
check("the HPA scales the Deployment on CPU utilisation",
      target.get("kind") == "Deployment" and target.get("name") == deploy["metadata"]["name"]
      and any(m.get("resource", {}).get("name") == "cpu"
              and m["resource"].get("target", {}).get("type") == "Utilization"
              for m in hpa["spec"].get("metrics", [])))
hs = hpa.get("spec", {})
check("HPA: 2 <= minReplicas <= maxReplicas",
      2 <= hs.get("minReplicas", 1) <= hs.get("maxReplicas", 0))
check("the PDB selects the Deployment's pods and leaves some up",
      pdb.get("spec", {}).get("selector", {}).get("matchLabels", {}).items() <= pod_labels.items()
      and (pdb["spec"].get("maxUnavailable", 99) < hs.get("minReplicas", 1)
           or 0 < pdb["spec"].get("minAvailable", 0) < hs.get("minReplicas", 1)))
route = [d for d in docs.get("grpcroute.yaml", []) if d.get("kind") == "GRPCRoute"]
check("the GRPCRoute sends hexaslide.v1.Hexaslide to the ClusterIP Service's gRPC port",
      route and any(b.get("name") == "hexaslide" and b.get("port") == grpc_port
                    for r in route[0]["spec"]["rules"] for b in r.get("backendRefs", []))
      and "`hexaslide.v1.Hexaslide`" in readme)

# 5. kustomize renders them (kubectl has kustomize built in; offline).
if shutil.which("kubectl"):
    r = subprocess.run(["kubectl", "kustomize", str(K8S)], capture_output=True, text=True, timeout=60)
    rendered = [d for d in yaml.safe_load_all(r.stdout) if d] if r.returncode == 0 else []
    kinds = sorted(d["kind"] for d in rendered)
    check(f"kubectl kustomize renders {len(rendered)} objects, all in namespace {kust.get('namespace')}",
          r.returncode == 0 and len(rendered) == sum(len(docs[f]) for f in listed if f in docs)
          and all(d["metadata"].get("namespace") == kust.get("namespace")
                  for d in rendered if d["kind"] != "Namespace"),
          r.stderr.strip() or kinds)
else:
    print("skip kubectl kustomize (no kubectl here)")

print(f"k8s checks: {passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
