// The timeline strip: per agent, lanes of tasks, actions, gesture phases and transitions
// read from the bake's trace (docs/bake.md, `--trace`), markers for interruptions and
// perceptions, a playhead; click or drag anywhere on it to seek.

const LANES = ['task', 'action', 'phase', 'transition'];

function shortCall(action) {
  // 'yuki.gesture("show_size", 1.0)' -> 'show_size', an id such as 's1' stays itself
  const call = /^[^.]+\.(\w+)\((.*)\)$/.exec(action ?? '');
  if (!call) return action ?? '';
  const first = /^"([^"]*)"/.exec(call[2]);
  return first ? (call[1] === 'gesture' ? first[1] : `${call[1]} "${first[1]}"`) : call[1];
}

// trace -> Map(entity -> {task: [], action: [], phase: [], transition: [], marks: []});
// an item is {start, end, label, kind, title}, a mark {time, kind, label}.
export function lanesOf(trace) {
  const entities = new Map();
  const lanes = (name) => {
    if (!entities.has(name)) {
      entities.set(name, { task: [], action: [], phase: [], transition: [], marks: [] });
    }
    return entities.get(name);
  };
  for (const name of trace.entities ?? []) lanes(name);
  const open = new Map(); // key -> item still running
  const begin = (key, lane, item) => { open.set(key, { lane, item }); };
  const close = (key, time) => {
    const running = open.get(key);
    if (!running) return;
    running.item.end = Math.max(time, running.item.start);
    running.lane.push(running.item);
    open.delete(key);
  };
  for (const e of trace.events) {
    const who = e.entity || 'outside';
    const taskKey = `task|${who}|${e.task}`;
    const actionKey = `action|${who}|${e.task}|${e.action}`;
    const phaseKey = `phase|${who}|${e.action}`;
    if (e.event === 'perception') {
      lanes(who).marks.push({ time: e.time, kind: 'perception',
        label: `${e.perception} (${e.source})` });
    } else if (e.action == null && e.task != null) {
      if (e.event === 'start' || e.event === 'resumed') {
        begin(taskKey, lanes(who).task, { start: e.time, label: e.task, kind: 'task',
          title: `task ${e.task} (priority ${e.priority ?? '?'})` });
      } else if (e.event === 'end' || e.event === 'suspended') {
        close(taskKey, e.time);
      }
    } else if (e.event === 'transition') {
      lanes(who).transition.push({ start: e.time, end: e.time + e.duration,
        label: `to ${e.to}`, kind: 'transition',
        title: `transition to ${e.to} (${e.reason}), ${e.duration.toFixed(3)} s` });
    } else if (e.action != null) {
      if (e.event === 'start') {
        begin(actionKey, lanes(who).action, { start: e.time, label: shortCall(e.action),
          kind: `action verb-${e.verb}`, title: e.action });
      } else if (e.event === 'end') {
        close(actionKey, e.time);
      } else if (e.event === 'phase') {
        close(phaseKey, e.time);
        begin(phaseKey, lanes(who).phase, { start: e.time, label: e.phase,
          kind: `phase phase-${e.index % 4}`, title: `${shortCall(e.action)}: ${e.phase}` });
      } else if (e.event === 'rest') {
        close(phaseKey, e.time);
      } else if (e.event === 'interrupted') {
        close(phaseKey, e.time);
        lanes(who).marks.push({ time: e.time, kind: 'interrupted',
          label: `${shortCall(e.action)} interrupted in ${e.phase} by ${shortCall(e.by)}` });
      }
    }
  }
  for (const key of [...open.keys()]) close(key, trace.duration);
  return entities;
}

function element(tag, className, text) {
  const node = document.createElement(tag);
  if (className) node.className = className;
  if (text !== undefined) node.textContent = text;
  return node;
}

export class Strip {
  constructor(root, onSeek) {
    this.root = root;
    this.duration = 0;
    this.onSeek = onSeek;
    this.playhead = element('div', 'playhead');
    root.addEventListener('pointerdown', (event) => {
      if (!this.duration || !this.lane) return;
      root.setPointerCapture(event.pointerId);
      this.dragging = true;
      this.seekAt(event.clientX);
    });
    root.addEventListener('pointermove', (event) => {
      if (this.dragging) this.seekAt(event.clientX);
    });
    const stop = () => { this.dragging = false; };
    root.addEventListener('pointerup', stop);
    root.addEventListener('pointercancel', stop);
  }

  seekAt(clientX) {
    const box = this.lane.getBoundingClientRect();
    const fraction = Math.min(Math.max((clientX - box.left) / box.width, 0), 1);
    this.onSeek(fraction * this.duration);
  }

  percent(time) {
    return `${(100 * time / this.duration).toFixed(4)}%`;
  }

  row(label, className) {
    const row = element('div', `row ${className}`);
    row.append(element('div', 'label', label));
    const lane = element('div', 'lane');
    row.append(lane);
    this.rows.append(row);
    this.lane ??= lane;
    return lane;
  }

  // pageEvents: [[name, seconds], ...] the author fired from this page
  setTrace(trace, pageEvents) {
    this.duration = trace.duration;
    this.root.replaceChildren();
    this.rows = element('div', 'rows');
    this.lane = null;
    this.root.append(this.rows);
    const ruler = this.row('time', 'ruler');
    const step = this.duration > 60 ? 10 : this.duration > 20 ? 5 : 1;
    for (let t = 0; t <= this.duration; t += step) {
      const tick = element('div', 'tick', `${t}s`);
      tick.style.left = this.percent(t);
      ruler.append(tick);
    }
    const entities = lanesOf(trace);
    const fired = this.row('events', 'events');
    for (const [name, time] of pageEvents) {
      const mark = element('div', 'mark page-event', name);
      mark.style.left = this.percent(Math.min(time, this.duration));
      mark.title = `${name}@${time} (fired from this page)`;
      fired.append(mark);
    }
    for (const [name, lanes] of entities) {
      const marks = lanes.marks;
      const items = LANES.flatMap((lane) => lanes[lane]);
      if (!items.length && name === 'outside') {
        for (const m of marks) this.addMark(fired, m);
        continue;
      }
      this.row(name, 'agent');
      for (const laneName of LANES) {
        const lane = this.row(laneName, `lane-${laneName}`);
        lane.dataset.entity = name;
        lane.dataset.lane = laneName;
        for (const item of lanes[laneName]) {
          const node = element('div', `item ${item.kind}`, item.label);
          node.style.left = this.percent(item.start);
          node.style.width = this.percent(Math.max(item.end - item.start, 0));
          node.title = `${item.title}: ${item.start.toFixed(2)} to ${item.end.toFixed(2)} s`;
          Object.assign(node.dataset, { start: item.start, end: item.end, label: item.label });
          lane.append(node);
        }
        for (const m of marks) this.addMark(lane, m);
      }
    }
    this.rows.append(this.playhead);
  }

  addMark(lane, mark) {
    const node = element('div', `mark ${mark.kind}`);
    node.style.left = this.percent(mark.time);
    node.title = `${mark.label} at ${mark.time.toFixed(2)} s`;
    Object.assign(node.dataset, { time: mark.time, label: mark.label });
    lane.append(node);
  }

  setTime(time) {
    if (!this.duration || !this.lane) return;
    const fraction = Math.min(Math.max(time / this.duration, 0), 1);
    // the lanes start after the label column: place the playhead over them
    const left = this.lane.offsetLeft;
    const width = this.lane.offsetWidth;
    this.playhead.style.left = `${left + fraction * width}px`;
    this.playhead.dataset.time = time.toFixed(3);
  }
}
