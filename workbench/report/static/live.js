/* Live reload of a report served by `workbench report --serve`: the server tells this page, over
   server-sent events (/events), when a new page (preview, complete report or error) is published;
   the page then reloads itself, keeping its scroll position and the rule viewers' slider values. */
(function () {
  "use strict";
  var me = window.wbLive || { version: 0 }, KEY = "wb-live:" + location.pathname;
  function save() {
    var state = { x: window.scrollX, y: window.scrollY, viewers: {} };
    Array.prototype.forEach.call(document.querySelectorAll(".wb-viewer"), function (el) {
      if (el.wbViewer) state.viewers[el.getAttribute("data-rulebase")] = el.wbViewer.values.slice();
    });
    try { sessionStorage.setItem(KEY, JSON.stringify(state)); } catch (e) { /* private mode: no memory */ }
  }
  function restore() {
    var text = null;
    try { text = sessionStorage.getItem(KEY); } catch (e) { text = null; }
    if (!text) return;
    var state = JSON.parse(text);
    Array.prototype.forEach.call(document.querySelectorAll(".wb-viewer"), function (el) {
      var vals = state.viewers[el.getAttribute("data-rulebase")], v = el.wbViewer;
      if (!v || !vals || vals.length !== v.values.length) return;
      v.model.D.inputs.forEach(function (inp, i) { v.set(inp.name, vals[i]); });
    });
    window.scrollTo(state.x, state.y);
  }
  var badge = document.createElement("div");
  badge.className = "wb-live"; badge.id = "wb-live";
  badge.textContent = "live: " + me.kind + " " + me.version;
  function start() {
    document.body.appendChild(badge);
    restore();
    var source = new EventSource("/events?since=" + me.version);
    source.onmessage = function (ev) {
      var news = JSON.parse(ev.data);
      if (news.version !== me.version) { save(); source.close(); location.reload(); }
    };
    source.onopen = function () { badge.textContent = "live: " + me.kind + " " + me.version; };
    source.onerror = function () { badge.textContent = "live: no server (retrying)"; };
  }
  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start); else start();
})();
