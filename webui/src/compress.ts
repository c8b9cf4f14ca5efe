/** Compression in the browser's own streams: raw deflate for links, gzip for recording files. */

type Format = "deflate-raw" | "gzip";

async function pipe(bytes: Uint8Array, stream: CompressionStream | DecompressionStream): Promise<Uint8Array> {
  const out = new Blob([bytes as BlobPart]).stream().pipeThrough(stream);
  return new Uint8Array(await new Response(out).arrayBuffer());
}

export const compress = (bytes: Uint8Array, format: Format): Promise<Uint8Array> =>
  pipe(bytes, new CompressionStream(format as CompressionFormat));

export const decompress = (bytes: Uint8Array, format: Format): Promise<Uint8Array> =>
  pipe(bytes, new DecompressionStream(format as CompressionFormat));

/** gzip's first two bytes: a file that starts with them is decompressed before parsing. */
export const isGzip = (b: Uint8Array): boolean => b.length > 1 && b[0] === 0x1f && b[1] === 0x8b;
