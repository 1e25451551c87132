// Model files a person chooses or drops on the start view: read, and sorted
// into the robot's model and the human models by what they hold.

/** A file's model: its JSON as written, or a file Storm wrote (DRN) as its text. */
export async function readModelFile(file) {
  const text = await file.text();
  if (/\.drn$/i.test(file.name) || /^(\s*\/\/[^\n]*\n)*\s*@type:/.test(text)) return { name: file.name, model: { drn: text } };
  try {
    return { name: file.name, model: JSON.parse(text) };
  } catch (error) {
    throw new Error(`${file.name}: not JSON (${error.message})`);
  }
}

/**
 * The robot's model and the human models, each with the file it came from.
 * The robot's is the first file that is not a JSON array; every other file
 * is the human models: each element of an array, or the file's one model.
 * So files in either order, or picked into the wrong inputs, go where they
 * belong.
 */
export function arrange(files) {
  const robotAt = files.findIndex((f) => !Array.isArray(f.model));
  const robot = robotAt < 0 ? null : files[robotAt];
  const humans = files
    .filter((_, at) => at !== robotAt)
    .flatMap((f) => (Array.isArray(f.model) ? f.model.map((model) => ({ name: f.name, model })) : [f]));
  return { robot, humans };
}
