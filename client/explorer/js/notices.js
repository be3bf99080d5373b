// What the page tells the user to do next, in plain words with the commands
// to copy: after an export (what was written, how to render it), and when the
// farm cannot be reached (how to connect). farm-client's options and config
// file are docs/scheduler.md's; farm-render's are docs/job-format.md's.

import { num } from './job-xml.js';
import { videoFrameCount } from './animation.js';

const CONFIG = '~/.config/volfarm';

// A word for the shell: quoted when it holds anything but safe characters.
export function shellWord(text) {
  return /^[A-Za-z0-9._\/:=@%+-]+$/.test(text) ? text : `'${String(text).replace(/'/g, `'\\''`)}'`;
}

// {text, commands} after `fileName` was saved. `state`: {video, keyframes}.
export function exportNotice(fileName, state, manifest) {
  const v = state.video;
  const n = state.keyframes.length;
  const video = fileName.replace(/\.xml$/, '') + '.mkv';
  const frames = videoFrameCount(v);
  const text = `Saved ${fileName} to the browser's downloads: ${n} keyframe${n === 1 ? '' : 's'}, ` +
    `${num(v.duration, 2)} s at ${num(v.fps, 3)} fps (${frames} frames of ${v.width}×${v.height}). ` +
    'In that folder, send it to the farm, or render it on this computer' +
    (manifest.dataset?.source === 'vdb' ? ` (--data-root: the folder that holds ${manifest.dataset.path})` : '') +
    ' (mpirun -np N farm-render … renders on N ranks):';
  const file = shellWord(fileName), out = shellWord(video);
  const commands = [`farm-client submit ${file} --watch --fetch ${out}`,
                    `farm-render ${file} -o ${out}${manifest.dataset?.source === 'vdb' ? ' --data-root DATA-FOLDER' : ''}`];
  return { text, commands: commands.join('\n') };
}

// {text, commands, after} for a farm that cannot be reached. `status`: GET
// /api/farm's {configured, server, message, setDir, key}; `reason`: what failed.
export function offlineNotice(status, reason) {
  const set = shellWord(status.setDir || 'SET-FOLDER');
  const after = `${reason ? `(${reason}.) ` : ''}Meanwhile exploring and exporting work: save the job XML and send ` +
    'it later with farm-client submit FILE.xml.';
  if (status.configured === false) {
    return {
      text: 'This page is not connected to a render farm: farm-client view was started without the farm\'s address ' +
        'and keys, so it can explore and export but not send. To connect, make yourself a key, give its public half ' +
        '(client.pub) to the farm\'s operator and get the farm\'s address and server.pub in return, write them into ' +
        'farm-client\'s settings, and start this page again:',
      commands: [`farm-client keygen ${CONFIG}/key`,
                 `mkdir -p ${CONFIG} && cat > ${CONFIG}/client.toml <<EOF`,
                 'server = "tcp://FARM-HOST:5555"',
                 'server-key = "$HOME/.config/volfarm/server.pub"',
                 'key = "$HOME/.config/volfarm/key"',
                 'EOF',
                 `farm-client view ${set}`].join('\n'),
      after,
    };
  }
  if (/refused this client's key/.test(reason || '')) {
    return {
      text: `The farm at ${status.server} does not know this page's key: its operator must add your public key ` +
        `(client.pub in ${status.key || 'the folder farm-client keygen made'}) to the farm's clients folder. Then try again.`,
      commands: `cat ${shellWord((status.key || `${CONFIG}/key`) + '/client.pub')}`,
      after,
    };
  }
  const m = /^tcp:\/\/([^:/]+):(\d+)$/.exec(status.server || '');
  const host = m ? m[1] : 'FARM-HOST', port = m ? m[2] : '5555';
  return {
    text: `The farm at ${status.server || '(no address)'} does not answer. Is it running, and can this computer ` +
      'reach it? The first command asks it. From outside the farm\'s network, open a tunnel through its login node ' +
      'and start this page through the tunnel:',
    commands: [`farm-client list`,
               `ssh -N -L ${port}:${host}:${port} YOU@LOGIN-NODE &`,
               `farm-client --server tcp://127.0.0.1:${port} view ${set}`].join('\n'),
    after,
  };
}
