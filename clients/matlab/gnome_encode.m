function scores = gnome_encode(model, X)
%GNOME_ENCODE  Component scores of frames under a gnoME model (gnome.Model.transform).
%
%   SCORES = GNOME_ENCODE(MODEL, X) gives the n_frames x n_components scores of
%   the frames X under MODEL, a struct from GNOME_LOAD or the name of a model
%   file.  X is n_frames x n_vars in mm, in the model's head frame, one row per
%   frame, column (m - 1) * n_dims + a holding axis a of marker m (1-based; the
%   markers in the order of MODEL.markers).  Coordinates held as an
%   n_frames x n_markers x n_dims array become X with
%     X = reshape(permute(coords, [1 3 2]), size(coords, 1), []);
%
%   Components are scored one after another, exactly as in fitting: with the
%   residual R = X - mean, component k's score is
%     score_k = R(:, guide_columns) * direction,
%   then R = R - GNOME_BASIS(component_k, score_k) * coefficients, so the score
%   of component k depends only on components 1 to k.  Beyond a component's
%   training range the higher powers are held (see GNOME_BASIS).
%
%   A frame with a missing (NaN) or infinite value gets NaN scores, as frames
%   lacking a marker get empty parameters from `gnome encode`.  These clients do
%   not align heads or fill gaps (`gnome encode` does, from the model file's
%   alignment and max_gap_frames).
%
%   Example:
%     model = gnome_load('gnome.json');
%     scores = gnome_encode(model, X);
%     jaw = scores(:, 1);
%
%   See also GNOME_LOAD, GNOME_DECODE, GNOME_BASIS.

  if ischar(model) || isstring(model)
    model = gnome_load(model);
  end
  if ~isnumeric(X) || ~isreal(X) || ndims(X) ~= 2
    error('gnome:encode:X', 'gnome_encode: X must be a real numeric matrix n_frames x n_vars, got a %s of size %s', ...
          class(X), mat2str(size(X)));
  end
  if size(X, 2) ~= model.n_vars
    error('gnome:encode:columns', 'gnome_encode: X has %d columns, the model has %d (%d markers x %d dimensions)', ...
          size(X, 2), model.n_vars, model.n_vars / model.n_dims, model.n_dims);
  end
  X = double(X);
  components = model.components;
  n_components = numel(components);
  % Each direction placed in its guide columns: one product scores every component's raw projection.
  embedded = zeros(model.n_vars, n_components);
  for k = 1:n_components
    embedded(components(k).guide_columns, k) = components(k).direction;
  end
  scores = X * embedded - model.mean * embedded;
  for k = 1:n_components - 1
    later = k + 1:n_components;
    basis = gnome_basis(components(k), scores(:, k));
    % What component k predicts, projected on each later direction, leaves the later scores.
    scores(:, later) = scores(:, later) - basis * (components(k).coefficients * embedded(:, later));
  end
  scores(any(~isfinite(X), 2), :) = NaN;
end
