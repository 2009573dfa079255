// Horner unit: RG <- B; RG <- A*t + B; RG <- RG*t; RG <- RG + C; RG <- RG*t;
// RG <- RG + D, one multiplier and one adder, 6 cycles a pixel, t = j/2^k.
// Every product and sum is fitted to the 26-bit internal word (saturating).
module horner_unit (
  input clk,
  input rst,
  input in_valid,
  output in_ready,
  input signed [25:0] a, b, c, d,
  input [3:0] k,
  input closes,
  output reg out_valid,
  output signed [25:0] rg
);
  function signed [25:0] fit;
    input signed [41:0] v;
    begin
      if (&v[41:25] || ~|v[41:25]) fit = v[25:0];
      else if (v[41]) fit = {1'b1, {25{1'b0}}};
      else fit = {1'b0, {25{1'b1}}};
    end
  endfunction
  reg signed [25:0] ra, rb, rc, rd, rgr;
  reg [3:0] rk;
  reg [10:0] j, last;
  reg [2:0] step;
  reg busy;
  wire final_step = busy && step == 3'd5 && j == last;
  assign in_ready = !busy || final_step;
  assign rg = rgr;
  // MX1: A at step 2, RG at steps 3 and 5; MUL = (MX1 * j) >>> k, fitted.
  wire signed [25:0] mx1 = (step == 3'd1) ? ra : rgr;
  wire signed [37:0] prod = mx1 * $signed({1'b0, j});
  wire signed [37:0] prod_t = prod >>> rk;
  wire signed [41:0] prod_w = prod_t;
  wire signed [25:0] mul = fit(prod_w);
  // MX2: B at step 1, C at step 4, D at step 6, MUL otherwise; BK passes RG at 2, 4, 6.
  wire signed [25:0] mx2 = (step == 3'd0) ? rb : (step == 3'd3) ? rc : (step == 3'd5) ? rd : mul;
  wire signed [25:0] bk = (step == 3'd1 || step == 3'd3 || step == 3'd5) ? rgr : 26'sd0;
  wire signed [41:0] sm_w = bk + mx2;
  wire signed [25:0] sm = fit(sm_w);
  always @(posedge clk) begin
    if (rst) begin
      busy <= 1'b0; out_valid <= 1'b0; step <= 3'd0; j <= 11'd0;
    end else begin
      out_valid <= busy && step == 3'd5;
      if (busy) begin
        rgr <= sm;
        if (step == 3'd5) begin
          step <= 3'd0; j <= j + 11'd1;
          if (j == last) busy <= 1'b0;
        end else step <= step + 3'd1;
      end
      if (in_valid && in_ready) begin
        ra <= a; rb <= b; rc <= c; rd <= d; rk <= k;
        last <= (11'd1 << k) + {10'd0, closes} - 11'd1;
        j <= 11'd0; step <= 3'd0; busy <= 1'b1;
      end
    end
  end
endmodule
