"""The Foxglove WebSocket server (foxglove-sdk's, `run --foxglove`): a client that speaks the
Foxglove protocol (here: a headless browser's WebSocket) is told run.mcap's channels with their
Foxglove schemas and gets the run's messages live as they are logged."""
import json

from tensegrity_base.daemon.runlog import RunLog
from tensegrity_base.view.record import FoxgloveRecorder

CLIENT = """async ([url, topic]) => {
  const ws = new WebSocket(url, ["foxglove.sdk.v1", "foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  const texts = [];
  let binaries = 0;
  await new Promise((ok, fail) => { ws.onopen = ok; ws.onerror = () => fail(new Error("no connection")); });
  ws.onmessage = (ev) => { if (typeof ev.data === "string") texts.push(JSON.parse(ev.data)); else binaries += 1; };
  await new Promise((r) => setTimeout(r, 500));
  const channels = texts.filter((m) => m.op === "advertise").flatMap((m) => m.channels);
  const ch = channels.find((c) => c.topic === topic);
  if (ch) ws.send(JSON.stringify({op: "subscribe", subscriptions: [{id: 1, channelId: ch.id}]}));
  window.fox = {ws, texts, channels, get binaries() { return binaries; }};
  return {protocol: ws.protocol, server: texts.filter((m) => m.op === "serverInfo").length,
          channels: channels.map((c) => [c.topic, c.schemaName, c.encoding])};
}"""


def test_foxglove_clients_see_the_channels_and_get_poses_live(tmp_path, browser):
    rec = FoxgloveRecorder(tmp_path, ws=("127.0.0.1", 0))
    log = RunLog(tmp_path, {"mode": "closed", "robot": "sil"}, observers=[rec])
    try:
        log.write("pose", valid=True, used=True, pose=[0.3, 0.6, 0.0], face="0,2,5")
        page = browser.new_page()
        info = page.evaluate(CLIENT, [f"ws://127.0.0.1:{rec.ws_port}", "/tf"])
        assert info["server"] == 1 and info["protocol"].startswith("foxglove.")
        channels = {t: (s, e) for t, s, e in info["channels"]}
        assert channels["/tf"] == ("foxglove.FrameTransform", "protobuf")
        assert channels["/camera/image"] == ("foxglove.CompressedImage", "protobuf")
        assert channels["/struts/telemetry"] == ("tensegrity.RunLogRecord", "json")
        page.wait_for_timeout(300)  # the subscription reaches the server
        for k in range(5):
            log.write("pose", valid=True, used=True, pose=[0.3 + 0.05 * k, 0.6, 0.0], face="0,2,5")
        page.wait_for_function("window.fox.binaries >= 5", timeout=5000)
        page.close()
    finally:
        log.close(success=False, reason="test over")
    assert json.loads((tmp_path / "summary.json").read_text())["reason"] == "test over"


def test_a_busy_foxglove_port_is_reported_and_run_mcap_is_still_written(tmp_path, capsys):
    import socket

    from tensegrity_base.view.mcap_read import read_mcap

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        rec = FoxgloveRecorder(tmp_path, ws=("127.0.0.1", port))
    assert rec.server is None
    assert f"foxglove: cannot serve on 127.0.0.1:{port}" in capsys.readouterr().err
    log = RunLog(tmp_path, {"mode": "closed"}, observers=[rec])
    log.write("pose", valid=True, used=True, pose=[0.3, 0.6, 0.0], face="0,2,5")
    log.close(success=True, reason="goal reached")
    assert read_mcap(tmp_path / "run.mcap").counts["/tf"] == 1
