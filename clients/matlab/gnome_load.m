function model = gnome_load(path)
%GNOME_LOAD  Read a gnoME model file (JSON, format "gnome-model", version 1).
%
%   MODEL = GNOME_LOAD(PATH) reads the model file PATH, as the workflow writes
%   it to results/models/{model}.json or `gnome fit` writes it, checks it and
%   returns a struct for GNOME_ENCODE and GNOME_DECODE:
%
%     format, version   'gnome-model', 1
%     n_dims            coordinates per marker: 3 (x lateral, y anterior,
%                       z vertical) or 2 (midsagittal: anterior, vertical)
%     markers           1 x n_markers cell array of marker names, in column
%                       order ({} when the file names none)
%     n_vars            number of data columns, n_markers * n_dims
%     n_frames          training frames; total_variance as in the file
%     mean              1 x n_vars, the mean frame
%     components        1 x n_components struct array, in the order found:
%       name            the component's name
%       degree          polynomial degree, 1 to 5
%       guide_columns   1 x n_guide column indices, 1-BASED (the file holds
%                       them 0-based; 1:n_vars for a plain model)
%       guide_markers, guide_axes   as in the file ([] for a plain model)
%       direction       n_guide x 1 unit vector over guide_columns
%       score_mean, score_std, score_min, score_max   training score statistics
%       coefficients    (degree + 1) x n_vars regression of the residual on
%                       [1, z, ..., z^degree], z = (score - score_mean) / score_std
%       variance_explained   cumulative, after this component
%     alignment, max_gap_frames   as in the file ([] when absent); these clients
%                       do not align or fill gaps: frames given to GNOME_ENCODE
%                       must already be in the model's head frame
%
%   Data columns are numbered marker_index * n_dims + axis from 0 in the file,
%   so in MATLAB/Octave column (m - 1) * n_dims + a holds axis a of marker m.
%
%   Needs jsondecode: MATLAB R2016b or later, or GNU Octave 7 or later.
%
%   Example:
%     model = gnome_load('results/models/gnome.json');
%     scores = gnome_encode(model, X);        % X: n_frames x n_vars, mm
%     X_hat = gnome_decode(model, scores);
%
%   See also GNOME_ENCODE, GNOME_DECODE, GNOME_BASIS.

  if ~(ischar(path) || (isstring(path) && isscalar(path)))
    error('gnome:load:path', 'gnome_load: PATH must be a file name, got a %s', class(path));
  end
  path = char(path);
  if exist('jsondecode') == 0
    error('gnome:load:jsondecode', ...
          'gnome_load: needs jsondecode (MATLAB R2016b or later, GNU Octave 7 or later)');
  end
  if exist(path, 'file') ~= 2
    error('gnome:load:missing', '%s: no such model file', path);
  end
  try
    doc = jsondecode(fileread(path));
  catch failure
    error('gnome:load:json', '%s: not valid JSON (%s)', path, failure.message);
  end
  if ~isstruct(doc) || ~isfield(doc, 'format') || ~isequal(doc.format, 'gnome-model')
    error('gnome:load:format', '%s: not a gnome-model file (key ''format'' is missing or different)', path);
  end
  if ~isfield(doc, 'version') || ~isequal(doc.version, 1)
    found = 'missing';
    if isfield(doc, 'version')
      found = jsonencode(doc.version);
    end
    error('gnome:load:version', '%s: format version %s is not supported (these clients read version 1)', ...
          path, found);
  end
  for key = {'mean', 'components', 'n_frames', 'total_variance'}
    if ~isfield(doc, key{1})
      error('gnome:load:key', '%s: malformed model file (key ''%s'' is missing)', path, key{1});
    end
  end

  model = struct();
  model.format = doc.format;
  model.version = doc.version;
  model.n_dims = 3;
  if isfield(doc, 'n_dims') && ~isempty(doc.n_dims)
    model.n_dims = double(doc.n_dims);
  end
  model.mean = reshape(double(doc.mean), 1, []);
  n_vars = numel(model.mean);
  model.n_vars = n_vars;
  model.markers = {};
  if isfield(doc, 'markers') && ~isempty(doc.markers)
    model.markers = reshape(cellstr(doc.markers), 1, []);
    if numel(model.markers) * model.n_dims ~= n_vars
      error('gnome:load:markers', '%s: %d markers x %d dimensions do not match the %d values of ''mean''', ...
            path, numel(model.markers), model.n_dims, n_vars);
    end
  end
  model.n_frames = double(doc.n_frames);
  model.total_variance = double(doc.total_variance);
  model.alignment = [];
  if isfield(doc, 'alignment')
    model.alignment = doc.alignment;
  end
  model.max_gap_frames = [];
  if isfield(doc, 'max_gap_frames')
    model.max_gap_frames = doc.max_gap_frames;
  end

  % jsondecode gives a struct array when all components have the same keys, a cell array otherwise.
  listed = doc.components;
  if isstruct(listed)
    listed = num2cell(listed);
  end
  if isempty(listed)
    error('gnome:load:components', '%s: the model has no components', path);
  end
  fields = {'name', 'degree', 'guide_markers', 'guide_axes', 'guide_columns', 'direction', ...
            'score_mean', 'score_std', 'score_min', 'score_max', 'coefficients', 'variance_explained'};
  components = cell(1, numel(listed));
  for k = 1:numel(listed)
    raw = listed{k};
    for f = fields
      if ~isfield(raw, f{1})
        error('gnome:load:key', '%s: malformed model file (component %d has no key ''%s'')', path, k, f{1});
      end
    end
    label = sprintf('component %d (''%s'')', k, char(raw.name));
    c = struct();
    c.name = char(raw.name);
    c.degree = double(raw.degree);
    if ~isscalar(c.degree) || c.degree ~= round(c.degree) || c.degree < 1 || c.degree > 5
      error('gnome:load:degree', '%s: %s: degree must be an integer from 1 to 5, got %s', ...
            path, label, jsonencode(raw.degree));
    end
    c.guide_markers = raw.guide_markers;
    c.guide_axes = raw.guide_axes;
    if isempty(raw.guide_columns)
      c.guide_columns = 1:n_vars;   % a plain model: every column
    else
      columns = reshape(double(raw.guide_columns), 1, []);
      bad = columns(columns ~= round(columns) | columns < 0 | columns >= n_vars);
      if ~isempty(bad)
        error('gnome:load:columns', '%s: %s: guide_columns must be integers from 0 to %d (0-based), got %s', ...
              path, label, n_vars - 1, mat2str(bad));
      end
      c.guide_columns = columns + 1;   % 0-based in the file, 1-based here
    end
    c.direction = reshape(double(raw.direction), [], 1);
    if numel(c.direction) ~= numel(c.guide_columns)
      error('gnome:load:shape', '%s: %s: direction has %d values for %d guide columns', ...
            path, label, numel(c.direction), numel(c.guide_columns));
    end
    for f = {'score_mean', 'score_std', 'score_min', 'score_max', 'variance_explained'}
      c.(f{1}) = double(raw.(f{1}));
    end
    c.coefficients = double(raw.coefficients);
    if ~isequal(size(c.coefficients), [c.degree + 1, n_vars])
      error('gnome:load:shape', ['%s: %s: coefficients have shape %d x %d, expected %d x %d ' ...
            '(degree + 1 rows, one column per data column)'], ...
            path, label, size(c.coefficients, 1), size(c.coefficients, 2), c.degree + 1, n_vars);
    end
    components{k} = c;
  end
  model.components = [components{:}];
end
