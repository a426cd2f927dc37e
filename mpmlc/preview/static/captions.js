// WebVTT as `mpmlc bake --captions` writes it (docs/bake.md): numbered cues, one
// "HH:MM:SS.mmm --> HH:MM:SS.mmm" line, then text with an optional <v name> voice.

function seconds(stamp) {
  const parts = stamp.trim().split(':').map(Number);
  return parts.reduce((total, part) => total * 60 + part, 0);
}

export function parseVtt(text) {
  const cues = [];
  for (const block of text.replace(/\r/g, '').split(/\n\n+/)) {
    const lines = block.split('\n');
    const at = lines.findIndex((line) => line.includes('-->'));
    if (at < 0) continue;
    const [from, to] = lines[at].split('-->');
    let body = lines.slice(at + 1).join('\n');
    let voice = '';
    const tagged = body.match(/^<v ([^>]*)>/);
    if (tagged) {
      voice = tagged[1];
      body = body.slice(tagged[0].length);
    }
    cues.push({ start: seconds(from), end: seconds(to.trim().split(/\s+/)[0]), voice,
      text: body.replace(/<[^>]*>/g, '') });
  }
  return cues;
}

export function activeCues(cues, time) {
  return cues.filter((cue) => cue.start <= time && time < cue.end);
}
