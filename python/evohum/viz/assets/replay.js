(function () {
"use strict";
var api = { ready: false, errors: [] };
window.evohum = api;
window.addEventListener("error", function (e) { api.errors.push(String(e.message)); });
function fatal(msg) {
  var el = document.getElementById("fatal");
  el.textContent = msg; el.style.display = "block";
  console.error("evohum replay: " + msg);
}
if (typeof THREE === "undefined") { fatal("three.js is missing from this page."); return; }

var D = JSON.parse(document.getElementById("evohum-data").textContent);
var SATURATED = 0xd62728;
var FPS = D.fps, NF = D.n_frames, T0 = D.t0, NL = D.links.length;
var DURATION = (NF - 1) / FPS;

function i16(b64) {
  var s = atob(b64), n = s.length, u = new Uint8Array(n);
  for (var i = 0; i < n; i++) u[i] = s.charCodeAt(i);
  return new Int16Array(u.buffer);
}
function vec3(enc) {
  var q = i16(enc.b64), out = new Float32Array(q.length);
  for (var i = 0; i < q.length; i++) { var a = i % 3; out[i] = enc.lo[a] + (q[i] + 32767) * enc.scale[a]; }
  return out;
}
function quats(b64) {
  var q = i16(b64), out = new Float32Array(q.length);
  for (var i = 0; i < q.length; i++) out[i] = q[i] / 32767;
  return out;
}

// ---- renderer, scene, camera -------------------------------------------------------
var renderer;
try {
  renderer = new THREE.WebGLRenderer({ antialias: true });
} catch (e) {
  fatal("This replay needs WebGL, which this browser could not start (" + e.message + ").");
  return;
}
renderer.setPixelRatio(window.devicePixelRatio || 1);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.shadowMap.enabled = true;
renderer.shadowMap.type = THREE.PCFSoftShadowMap;
var canvas = renderer.domElement;
document.getElementById("view").appendChild(canvas);

var scene = new THREE.Scene();
scene.background = new THREE.Color(0xeef1f5);
var camera = new THREE.PerspectiveCamera(40, window.innerWidth / window.innerHeight, 0.01, 200);
camera.up.set(0, 0, 1);

var hemi = new THREE.HemisphereLight(0xffffff, 0x6a7788, 0.75);
hemi.position.set(0, 0, 1);
scene.add(hemi);
var F = D.floor;
var sun = new THREE.DirectionalLight(0xffffff, 0.7);
sun.position.set(F.cx + 1.2, F.cy - 0.8, 3.0);
sun.target.position.set(F.cx, F.cy, 0);
scene.add(sun); scene.add(sun.target);
sun.castShadow = true;
sun.shadow.mapSize.set(2048, 2048);
var sr = Math.min(F.size / 2, 4);
sun.shadow.camera.left = -sr; sun.shadow.camera.right = sr;
sun.shadow.camera.top = sr; sun.shadow.camera.bottom = -sr;
sun.shadow.camera.near = 0.5; sun.shadow.camera.far = 8;
sun.shadow.bias = -0.0004;

var floor = new THREE.Mesh(new THREE.PlaneGeometry(F.size, F.size),
  new THREE.MeshLambertMaterial({ color: 0xdde2e8 }));
floor.position.set(F.cx, F.cy, 0);
floor.receiveShadow = true;
scene.add(floor);
var grid = new THREE.GridHelper(F.size, Math.round(F.size / 0.1), 0x8d99a8, 0xc3cad3);
grid.rotation.x = Math.PI / 2;
grid.position.set(F.cx, F.cy, 0.0005);
scene.add(grid);

// ---- robots and props --------------------------------------------------------------
var edgeMat = new THREE.LineBasicMaterial({ color: 0x1d2430, transparent: true, opacity: 0.35 });
function tint(hex, side) {
  var c = new THREE.Color(hex);
  if (side > 0) c.offsetHSL(0, -0.05, 0.12);
  else if (side < 0) c.offsetHSL(0, 0, -0.08);
  return c;
}
function marker(color, radius, onTop) {
  var m = new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 12),
    new THREE.MeshBasicMaterial({ color: color, depthTest: !onTop, transparent: !!onTop }));
  if (onTop) m.renderOrder = 10;
  return m;
}
var tracks = D.tracks.map(function (tr, ti) {
  var T = { label: tr.label, color: tr.color, n: tr.n, offset: tr.offset,
            pos: vec3(tr.pos), quat: quats(tr.quat), pnames: tr.point_names,
            pts: tr.point_names.length ? vec3(tr.points) : new Float32Array(0),
            prnames: tr.prop_names,
            ppos: tr.prop_names.length ? vec3(tr.prop_pos) : new Float32Array(0),
            pquat: tr.prop_names.length ? quats(tr.prop_quat) : new Float32Array(0),
            root: new THREE.Group(), robot: new THREE.Group(), links: [], traces: [], paths: [],
            bodies: [], meshes: [], hl: null };
  T.root.add(T.robot);
  scene.add(T.root);
  for (var l = 0; l < NL; l++) { var g = new THREE.Group(); T.robot.add(g); T.links.push(g); T.meshes.push([]); }
  D.boxes.forEach(function (b) {
    var geo = new THREE.BoxGeometry(b.size[0], b.size[1], b.size[2]);
    var mesh = new THREE.Mesh(geo, new THREE.MeshStandardMaterial(
      { color: tint(tr.color, b.side), roughness: 0.7, metalness: 0.0 }));
    mesh.position.set(b.xyz[0], b.xyz[1], b.xyz[2]);
    mesh.quaternion.set(b.quat[1], b.quat[2], b.quat[3], b.quat[0]);
    mesh.castShadow = true; mesh.receiveShadow = true;
    mesh.name = b.name;
    mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(geo), edgeMat));
    T.links[b.li].add(mesh);
    mesh.userData.base = mesh.material.color.clone();
    T.meshes[b.li].push(mesh);
  });
  // links lit while a joint moving them is at its motor's effort (evohum: saturated)
  if (tr.highlight) {
    var hs = atob(tr.highlight.bits), hb = new Uint8Array(hs.length);
    for (var hi = 0; hi < hs.length; hi++) hb[hi] = hs.charCodeAt(hi);
    T.hl = { links: tr.highlight.links, bits: hb, lit: tr.highlight.links.map(function () { return false; }) };
  }
  var np_ = T.pnames.length, nk = T.prnames.length;
  D.props.forEach(function (p) {
    if (p.kind === "bar") {
      var bar = new THREE.Mesh(new THREE.CylinderGeometry(p.radius, p.radius, p.width, 24),
        new THREE.MeshStandardMaterial({ color: p.color, roughness: 0.5 }));
      bar.position.set(p.x, p.y, p.height);   // CylinderGeometry's axis is y: across the robot
      bar.castShadow = true;
      T.root.add(bar);
      if (p.posts) {
        [-1, 1].forEach(function (s) {
          var post = new THREE.Mesh(new THREE.BoxGeometry(0.016, 0.016, p.height + p.radius),
            new THREE.MeshStandardMaterial({ color: 0x8a8f96, roughness: 0.6 }));
          post.position.set(p.x, p.y + s * (p.width / 2 + 0.01), (p.height + p.radius) / 2);
          post.castShadow = true;
          T.root.add(post);
        });
      }
    } else if (p.kind === "point") {
      var m = marker(p.color, p.radius, false);
      m.position.set(p.xyz[0], p.xyz[1], p.xyz[2]);
      T.root.add(m);
      var stem = new THREE.BufferGeometry().setFromPoints(
        [new THREE.Vector3(p.xyz[0], p.xyz[1], 0), new THREE.Vector3(p.xyz[0], p.xyz[1], p.xyz[2])]);
      T.root.add(new THREE.Line(stem, new THREE.LineBasicMaterial({ color: p.color, transparent: true, opacity: 0.5 })));
    } else if (p.kind === "trace") {
      var j = T.pnames.indexOf(p.point);
      var mk = marker(p.color, 0.011, true);
      T.root.add(mk);
      T.traces.push({ mesh: mk, j: j });
      if (p.path) {
        var arr = new Float32Array(T.n * 3);
        for (var f = 0; f < T.n; f++)
          for (var a = 0; a < 3; a++) arr[3 * f + a] = T.pts[(f * np_ + j) * 3 + a];
        var pg = new THREE.BufferGeometry();
        pg.setAttribute("position", new THREE.BufferAttribute(arr, 3));
        var line = new THREE.Line(pg, new THREE.LineBasicMaterial({ color: p.color, transparent: true, opacity: 0.55 }));
        T.root.add(line);
        T.paths.push(line);
      }
    } else if (p.kind === "ball") {
      // a sphere that moves and turns with the prop's recorded pose; a white seam ring,
      // tilted so that a roll in any direction shows
      var ball = new THREE.Group();
      var sph = new THREE.Mesh(new THREE.SphereGeometry(p.radius, 24, 16),
        new THREE.MeshStandardMaterial({ color: p.color, roughness: 0.8, metalness: 0.0 }));
      sph.castShadow = true; sph.receiveShadow = true;
      sph.name = p.name;
      ball.add(sph);
      var seam = new THREE.Mesh(new THREE.TorusGeometry(p.radius * 1.002, p.radius * 0.07, 6, 48),
        new THREE.MeshStandardMaterial({ color: 0xf4f4ee, roughness: 0.8 }));
      seam.rotation.x = 0.5;
      ball.add(seam);
      T.root.add(ball);
      T.bodies.push({ group: ball, j: T.prnames.indexOf(p.prop), prop: p.prop });
    } else if (p.kind === "block") {
      // a box prop of full extents p.size (m), posed as the prop (its centre frame)
      var block = new THREE.Group();
      var cube = new THREE.Mesh(new THREE.BoxGeometry(p.size[0], p.size[1], p.size[2]),
        new THREE.MeshStandardMaterial({ color: p.color, roughness: 0.7, metalness: 0.0 }));
      cube.castShadow = true; cube.receiveShadow = true;
      cube.name = p.name;
      block.add(cube);
      block.add(new THREE.LineSegments(new THREE.EdgesGeometry(cube.geometry),
        new THREE.LineBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.35 })));
      T.root.add(block);
      T.bodies.push({ group: block, j: T.prnames.indexOf(p.prop), prop: p.prop });
    } else if (p.kind === "prop_trace") {
      var jp = T.prnames.indexOf(p.prop);
      var parr = new Float32Array(T.n * 3);
      for (var fp = 0; fp < T.n; fp++)
        for (var ap = 0; ap < 3; ap++) parr[3 * fp + ap] = T.ppos[(fp * nk + jp) * 3 + ap];
      var ppg = new THREE.BufferGeometry();
      ppg.setAttribute("position", new THREE.BufferAttribute(parr, 3));
      var pline = new THREE.Line(ppg, new THREE.LineBasicMaterial({ color: p.color, transparent: true, opacity: 0.7 }));
      T.root.add(pline);
      T.paths.push(pline);
    }
  });
  var lab = document.createElement("div");
  lab.className = "tlabel"; lab.textContent = tr.label; lab.style.background = tr.color;
  document.getElementById("labels").appendChild(lab);
  T.labelEl = lab;
  return T;
});

// ---- legend ------------------------------------------------------------------------
(function () {
  document.getElementById("title").textContent = D.title;
  document.title = D.title;
  var lg = document.getElementById("legend");
  function add(color, text) {
    var sw = document.createElement("span"); sw.className = "sw"; sw.style.background = color;
    lg.appendChild(sw); lg.appendChild(document.createTextNode(text));
  }
  tracks.forEach(function (T) { add(T.color, T.label); });
  D.props.forEach(function (p) {
    if (p.kind === "bar") add(p.color, p.name + " (" + (p.height * 100).toFixed(1) + " cm)");
    else if (p.kind === "point") add(p.color, p.name);
    else if (p.kind === "ball" || p.kind === "block") add(p.color, p.name);
    else if (p.kind === "prop_trace") add(p.color, p.name + " (path)");
    else add(p.color, p.name + " (live)");
  });
  lg.appendChild(document.createTextNode("  \u00b7 lighter boxes: left side"));
  if (tracks.some(function (T) { return T.hl; })) {
    add("#d62728", "a joint's motor at its effort (saturated)");
  }
})();

// ---- frames ------------------------------------------------------------------------
var frame = -1, tcur = 0, playing = !!D.autoplay, speed = 1, loop = true, follow = false;
var dirty = true, renderCount = 0, renderedFrame = -1;
var slider = document.getElementById("slider"), timeEl = document.getElementById("time");
var playBtn = document.getElementById("play");
slider.max = String(NF - 1);
function fmt(t) { return t.toFixed(2) + " s"; }
function applyFrame(k) {
  k = Math.max(0, Math.min(NF - 1, k | 0));
  frame = k;
  tracks.forEach(function (T) {
    var f = Math.max(0, Math.min(T.n - 1, k - T.offset));
    for (var l = 0; l < NL; l++) {
      var p = 3 * (f * NL + l), q = 4 * (f * NL + l), g = T.links[l];
      g.position.set(T.pos[p], T.pos[p + 1], T.pos[p + 2]);
      g.quaternion.set(T.quat[q + 1], T.quat[q + 2], T.quat[q + 3], T.quat[q]).normalize();
    }
    if (T.hl) {
      var K = T.hl.links.length;
      for (var k2 = 0; k2 < K; k2++) {
        var on = T.hl.bits[f * K + k2] === 1;
        if (on === T.hl.lit[k2]) continue;
        T.hl.lit[k2] = on;
        T.meshes[T.hl.links[k2]].forEach(function (mesh) {
          if (on) mesh.material.color.setHex(SATURATED); else mesh.material.color.copy(mesh.userData.base);
        });
      }
    }
    var np_ = T.pnames.length;
    T.traces.forEach(function (tr) {
      var o = 3 * (f * np_ + tr.j);
      tr.mesh.position.set(T.pts[o], T.pts[o + 1], T.pts[o + 2]);
    });
    var nk = T.prnames.length;
    T.bodies.forEach(function (b) {
      var p = 3 * (f * nk + b.j), q = 4 * (f * nk + b.j);
      b.group.position.set(T.ppos[p], T.ppos[p + 1], T.ppos[p + 2]);
      b.group.quaternion.set(T.pquat[q + 1], T.pquat[q + 2], T.pquat[q + 3], T.pquat[q]).normalize();
    });
  });
  slider.value = String(k);
  timeEl.textContent = fmt(T0 + k / FPS) + " / " + fmt(T0 + DURATION);
  dirty = true;
}
function frameOf(t) { return Math.max(0, Math.min(NF - 1, Math.floor(t * FPS + 1e-6))); }
function setPlaying(p) {
  playing = p;
  playBtn.textContent = p ? "Pause" : "Play";
  if (p && !loop && frame >= NF - 1) tcur = 0;
}
function seek(k) { tcur = k / FPS; applyFrame(k); }

// ---- view modes --------------------------------------------------------------------
var viewSel = document.getElementById("view-select"), mode = 0;
tracks.forEach(function (T, i) {
  var o = document.createElement("option"); o.value = String(i); o.textContent = T.label;
  viewSel.appendChild(o);
});
if (tracks.length > 1) {
  var o = document.createElement("option"); o.value = "sbs"; o.textContent = "side by side";
  viewSel.appendChild(o);
} else {
  document.getElementById("viewlabel").style.display = "none";
}
var orbit = { target: new THREE.Vector3(), r: 1.5, az: -2.3, el: 0.32 };
function resetCamera() {
  var v = D.views[mode === "sbs" ? tracks.length : mode];
  orbit.target.set(v.target[0], v.target[1], v.target[2]);
  orbit.r = v.distance; orbit.az = mode === "sbs" ? 0.5 : 0.75; orbit.el = 0.3;
  dirty = true;
}
function setMode(m) {
  mode = (m === "sbs" && tracks.length > 1) ? "sbs" : Math.max(0, Math.min(tracks.length - 1, parseInt(m, 10) || 0));
  viewSel.value = String(mode);
  tracks.forEach(function (T, i) {
    T.root.visible = (mode === "sbs" || mode === i);
    T.root.position.y = (mode === "sbs") ? i * D.spacing : 0;
    T.labelEl.style.display = (mode === "sbs") ? "block" : "none";
  });
  resetCamera();
}

// ---- orbit camera ------------------------------------------------------------------
function updateCamera() {
  if (follow) {
    var c = new THREE.Vector3(), n = 0;
    tracks.forEach(function (T) {
      if (!T.root.visible) return;
      var w = new THREE.Vector3(); T.links[0].getWorldPosition(w); c.add(w); n++;
    });
    if (n) { c.multiplyScalar(1 / n); orbit.target.x = c.x; orbit.target.y = c.y; }
  }
  var ce = Math.cos(orbit.el);
  camera.position.set(orbit.target.x + orbit.r * ce * Math.cos(orbit.az),
                      orbit.target.y + orbit.r * ce * Math.sin(orbit.az),
                      orbit.target.z + orbit.r * Math.sin(orbit.el));
  camera.lookAt(orbit.target);
}
var drag = null;
canvas.addEventListener("pointerdown", function (e) {
  drag = { x: e.clientX, y: e.clientY, pan: e.button !== 0 || e.shiftKey };
  canvas.setPointerCapture(e.pointerId);
});
canvas.addEventListener("pointermove", function (e) {
  if (!drag) return;
  var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  drag.x = e.clientX; drag.y = e.clientY;
  if (drag.pan) {
    camera.updateMatrixWorld();
    var right = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 0);
    var up = new THREE.Vector3().setFromMatrixColumn(camera.matrixWorld, 1);
    var k = 2 * orbit.r * Math.tan(camera.fov * Math.PI / 360) / window.innerHeight;
    orbit.target.addScaledVector(right, -dx * k).addScaledVector(up, dy * k);
  } else {
    orbit.az -= dx * 0.008;
    orbit.el = Math.max(-0.15, Math.min(1.5, orbit.el + dy * 0.008));
  }
  dirty = true;
});
function endDrag(e) { if (drag) { drag = null; try { canvas.releasePointerCapture(e.pointerId); } catch (x) {} } }
canvas.addEventListener("pointerup", endDrag);
canvas.addEventListener("pointercancel", endDrag);
canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
canvas.addEventListener("wheel", function (e) {
  e.preventDefault();
  orbit.r = Math.max(0.15, Math.min(30, orbit.r * Math.exp(e.deltaY * 0.0012)));
  dirty = true;
}, { passive: false });
canvas.addEventListener("dblclick", resetCamera);
window.addEventListener("resize", function () {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
  dirty = true;
});

// ---- controls ----------------------------------------------------------------------
playBtn.addEventListener("click", function () { setPlaying(!playing); });
slider.addEventListener("input", function () { seek(parseInt(slider.value, 10)); });
document.getElementById("speed").addEventListener("change", function (e) { speed = parseFloat(e.target.value); });
viewSel.addEventListener("change", function (e) { setMode(e.target.value); });
document.getElementById("loop").addEventListener("change", function (e) { loop = e.target.checked; });
document.getElementById("follow").addEventListener("change", function (e) { follow = e.target.checked; dirty = true; });
document.getElementById("paths").addEventListener("change", function (e) {
  var v = e.target.checked;
  tracks.forEach(function (T) { T.paths.forEach(function (l) { l.visible = v; }); });
  dirty = true;
});
document.addEventListener("keydown", function (e) {
  var tag = e.target && e.target.tagName;
  if (tag === "SELECT") return;
  if (e.key === " " && tag !== "BUTTON") { e.preventDefault(); setPlaying(!playing); }
  else if ((e.key === "ArrowRight" || e.key === "ArrowLeft") && e.target !== slider) {
    e.preventDefault(); setPlaying(false); seek(frame + (e.key === "ArrowRight" ? 1 : -1));
  }
});

// ---- loop --------------------------------------------------------------------------
var v3 = new THREE.Vector3();
function updateLabels() {
  if (mode !== "sbs") return;
  tracks.forEach(function (T) {
    var box = new THREE.Box3().setFromObject(T.robot);
    v3.set((box.min.x + box.max.x) / 2, (box.min.y + box.max.y) / 2, box.max.z + 0.04).project(camera);
    T.labelEl.style.left = ((v3.x + 1) / 2 * window.innerWidth) + "px";
    T.labelEl.style.top = ((1 - v3.y) / 2 * window.innerHeight) + "px";
  });
}
var last = null;
function tick(now) {
  requestAnimationFrame(tick);
  var dt = last === null ? 0 : Math.min(0.1, (now - last) / 1000);
  last = now;
  if (playing) {
    tcur += dt * speed;
    if (tcur > DURATION + 0.5 / FPS) {
      if (loop) tcur = 0; else { tcur = DURATION; setPlaying(false); }
    }
    var k = frameOf(tcur);
    if (k !== frame) applyFrame(k);
  }
  if (follow && playing) dirty = true;
  if (!dirty) return;
  dirty = false;
  updateCamera();
  renderer.render(scene, camera);
  updateLabels();
  renderedFrame = frame; renderCount++;
}

// ---- API (for tests and the console) -----------------------------------------------
api.nFrames = NF;
api.fps = FPS;
api.frame = function () { return frame; };
api.renderedFrame = function () { return renderedFrame; };
api.renderCount = function () { return renderCount; };
api.setFrame = function (k) { seek(k); };
api.play = function () { setPlaying(true); };
api.pause = function () { setPlaying(false); };
api.playing = function () { return playing; };
api.setSpeed = function (s) { speed = s; document.getElementById("speed").value = String(s); };
api.setView = function (m) { setMode(m); };
api.view = function () { return mode; };
api.setRobotVisible = function (v) { tracks.forEach(function (T) { T.robot.visible = !!v; }); dirty = true; };
function screenBox(obj) {  // an object's projected bounding box in pixels
  var box = new THREE.Box3().setFromObject(obj), r = null;
  for (var c = 0; c < 8; c++) {
    v3.set(c & 1 ? box.max.x : box.min.x, c & 2 ? box.max.y : box.min.y, c & 4 ? box.max.z : box.min.z).project(camera);
    var x = (v3.x + 1) / 2 * window.innerWidth, y = (1 - v3.y) / 2 * window.innerHeight;
    r = r ? { x0: Math.min(r.x0, x), y0: Math.min(r.y0, y), x1: Math.max(r.x1, x), y1: Math.max(r.y1, y) }
          : { x0: x, y0: y, x1: x, y1: y };
  }
  return r;
}
api.robotScreenBox = function (i) { return screenBox(tracks[i || 0].robot); };
api.linkPosition = function (i, name) {
  var l = D.links.indexOf(name); if (l < 0) return null;
  var w = new THREE.Vector3(); tracks[i || 0].links[l].getWorldPosition(w); return [w.x, w.y, w.z];
};
api.ballPosition = function (i, prop) {  // world centre of track i's ball (or block) of that prop, or null
  var b = ballOf(i, prop); if (!b) return null;
  var w = new THREE.Vector3(); b.group.getWorldPosition(w); return [w.x, w.y, w.z];
};
function ballOf(i, prop) { return tracks[i || 0].bodies.filter(function (x) { return x.prop === prop; })[0]; }
api.ballScreenBox = function (i, prop) {  // the ball's projected bounding box in pixels, or null
  var b = ballOf(i, prop); return b ? screenBox(b.group) : null;
};

setMode(0);
setPlaying(playing);
applyFrame(0);
requestAnimationFrame(tick);
api.litLinks = function (i) {  // names of the links of track i drawn as saturated now
  var T = tracks[i || 0];
  if (!T.hl) return [];
  return T.hl.links.filter(function (l, k) { return T.hl.lit[k]; }).map(function (l) { return D.links[l]; });
};
api.ready = true;
})();
