// Forward differences: v += d1; d1 += d2; d2 += d3, 1 pixel a cycle, t = j/2^k,
// k <= 10. Accumulators of 56 bits: the 26-bit internal word with 30 guard bits,
// holding the model's frac + 3k bits left-justified (saturating).
module fd_unit (
  input clk,
  input rst,
  input in_valid,
  output in_ready,
  input signed [25:0] a, b, c, d,
  input [3:0] k,
  input closes,
  output out_valid,
  output signed [25:0] p
);
  // The accumulators' word for this k, left-justified: `mx` is its largest value.
  function signed [55:0] fitk;
    input signed [59:0] v;
    input signed [55:0] mx;
    begin
      if (&v[59:55] || ~|v[59:55]) fitk = v[55:0];
      else if (v[59]) fitk = {1'b1, {55{1'b0}}};
      else fitk = mx;
    end
  endfunction
  reg signed [55:0] v, d1, d2, d3, rmx;
  reg [10:0] j, last;
  reg busy;
  assign out_valid = busy;
  assign in_ready = !busy || j == last;
  wire signed [55:0] v_out = v >>> 30;
  assign p = v_out[25:0];
  // Set-up: s = 3(MAX_K - k) justifies the model's words to this one.
  wire [5:0] k3 = {2'b0, k, 1'b0} + {2'b0, k};
  wire [5:0] s = 6'd30 - k3;
  wire signed [55:0] mx = ({1'b0, {55{1'b1}}} >> s) << s;
  wire signed [59:0] ax = a, bx = b, cx = c, dx = d;
  wire signed [59:0] a_j = ax <<< s;
  wire signed [55:0] b_h2 = fitk(bx <<< ({2'b0, k} + s), mx);
  wire signed [55:0] c_h1 = fitk(cx <<< ({1'b0, k, 1'b0} + s), mx);
  wire signed [59:0] s0_w = a_j + b_h2;
  wire signed [55:0] s0 = fitk(s0_w, mx);
  wire signed [59:0] d1_w = s0 + c_h1;
  wire signed [55:0] d1_0 = fitk(d1_w, mx);
  wire signed [55:0] a2 = fitk(ax <<< (s + 6'd1), mx);
  wire signed [55:0] a4 = fitk(ax <<< (s + 6'd2), mx);
  wire signed [59:0] d3_w = a4 + a2;
  wire signed [55:0] d3_0 = fitk(d3_w, mx);
  wire signed [55:0] b2_h2 = fitk(bx <<< ({2'b0, k} + s + 6'd1), mx);
  wire signed [59:0] d2_w = d3_0 + b2_h2;
  wire signed [55:0] d2_0 = fitk(d2_w, mx);
  wire signed [55:0] v_0 = fitk(dx <<< 30, mx);
  // One step.
  wire signed [59:0] v_w = v + d1, d1_w2 = d1 + d2, d2_w2 = d2 + d3;
  always @(posedge clk) begin
    if (rst) begin
      busy <= 1'b0; j <= 11'd0;
    end else begin
      if (busy) begin
        v <= fitk(v_w, rmx); d1 <= fitk(d1_w2, rmx); d2 <= fitk(d2_w2, rmx);
        j <= j + 11'd1;
        if (j == last) busy <= 1'b0;
      end
      if (in_valid && in_ready) begin
        v <= v_0; d1 <= d1_0; d2 <= d2_0; d3 <= d3_0; rmx <= mx;
        last <= (11'd1 << k) + {10'd0, closes} - 11'd1;
        j <= 11'd0; busy <= 1'b1;
      end
    end
  end
endmodule
