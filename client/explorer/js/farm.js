// The farm, as far as this page sees it: farm-client view's small HTTP API on
// the same loopback origin (docs/explorer.md, "The server"). The page never
// speaks ZeroMQ; farm-client does, with its own keys.
//   GET  /api/farm                  {configured, reachable, server, message}
//   POST /api/submit  (job XML)     {jobId, tasks} | {error}
//   GET  /api/jobs/ID/events        Server-Sent Events: "progress" {state, done, total, unit, eta, stage, error, final, preview}
//   POST /api/render  (image job XML)  its PNG once done (X-Job-Id, X-Result-Url, Server-Timing) | {error, jobId}
//   GET  /api/jobs/ID/preview.png   the job's live preview (the latest finished frame; `preview` numbers it, 0: none)
//   POST /api/jobs/ID/fetch         {url, bytes, file} | {error}

async function json(response) {
  let body = {};
  try {
    body = await response.json();
  } catch {
    body = { error: `HTTP ${response.status} ${response.statusText}` };
  }
  if (!response.ok && !body.error) body.error = `HTTP ${response.status}`;
  return body;
}

export async function farmStatus() {
  try {
    return await json(await fetch('/api/farm', { cache: 'no-store' }));
  } catch (e) {
    return { configured: false, reachable: false, message: `the page's server does not answer (${e.message})` };
  }
}

export async function submitJob(xml, fileName) {
  try {
    const r = await fetch('/api/submit', { method: 'POST', headers: { 'Content-Type': 'application/xml', 'X-File-Name': fileName }, body: xml });
    return { status: r.status, ...(await json(r)) };
  } catch (e) {
    return { status: 0, error: `the page's server does not answer (${e.message})` };
  }
}

// Calls onProgress(event) for every progress event until the final one;
// resolves with the final event, rejects when the stream fails for good.
export function watchJob(jobId, onProgress) {
  return new Promise((resolve, reject) => {
    const source = new EventSource(`/api/jobs/${encodeURIComponent(jobId)}/events`);
    let last = null;
    source.addEventListener('progress', (e) => {
      last = JSON.parse(e.data);
      onProgress(last);
      if (last.final) {
        source.close();
        resolve(last);
      }
    });
    source.addEventListener('failure', (e) => {
      source.close();
      reject(new Error(JSON.parse(e.data).error));
    });
    source.onerror = () => {
      // EventSource reconnects by itself while the server is there; a closed stream is the end.
      if (source.readyState === EventSource.CLOSED) reject(new Error(last ? 'the progress stream ended early' : 'no progress stream from the page\'s server'));
    };
  });
}

// Render this view: the image job's XML in, {status, blob, jobId, url,
// timing: {submit, render, fetch} ms on the page's server} | {status, error, jobId}.
export async function renderJob(xml, fileName) {
  try {
    const r = await fetch('/api/render', { method: 'POST', headers: { 'Content-Type': 'application/xml', 'X-File-Name': fileName }, body: xml });
    if (!r.ok) return { status: r.status, ...(await json(r)) };
    const timing = {};
    for (const m of (r.headers.get('Server-Timing') || '').matchAll(/([a-z]+);dur=([0-9.]+)/g)) timing[m[1]] = Number(m[2]);
    return { status: r.status, blob: await r.blob(), jobId: r.headers.get('X-Job-Id'), url: r.headers.get('X-Result-Url'), timing };
  } catch (e) {
    return { status: 0, error: `the page's server does not answer (${e.message})` };
  }
}

// The address of a job's live preview number `seq` (a new address for each, so the browser loads each one).
export function previewUrl(jobId, seq) {
  return `/api/jobs/${encodeURIComponent(jobId)}/preview.png?seq=${seq}`;
}

export async function fetchResult(jobId) {
  try {
    return await json(await fetch(`/api/jobs/${encodeURIComponent(jobId)}/fetch`, { method: 'POST' }));
  } catch (e) {
    return { error: `the page's server does not answer (${e.message})` };
  }
}
