"""What the client tests share: the paper machine's home pose and a JSON POST to the server's
HTTP listener (the answer the client's must equal)."""

import json
import urllib.request

HOME = [0.0, 0.0, 0.930172230640337, 0.0, 0.0, 0.0]


def http_post(server, path, body):
    req = urllib.request.Request(
        f"http://{server.http}{path}", data=json.dumps(body).encode(), headers={"content-type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())
