// Polynomial datapath, node set 1, horner evaluation: 14-bit node intensities
// aligned to the 26-bit internal word, coefficients registered once, pixels
// rounded (half up) and saturated to the 14-bit output word.
module poly_top (
  input clk,
  input rst,
  input in_valid,
  output in_ready,
  input signed [13:0] n0,
  input signed [13:0] n1,
  input signed [13:0] n2,
  input signed [13:0] n3,
  input [3:0] k,
  input closes,
  output out_valid,
  output signed [13:0] pixel
);
  function signed [25:0] fit_in;
    input signed [41:0] v;
    begin
      if (&v[41:25] || ~|v[41:25]) fit_in = v[25:0];
      else if (v[41]) fit_in = {1'b1, {25{1'b0}}};
      else fit_in = {1'b0, {25{1'b1}}};
    end
  endfunction
  function signed [13:0] fit_out;
    input signed [53:0] v;
    begin
      if (&v[53:13] || ~|v[53:13]) fit_out = v[13:0];
      else if (v[53]) fit_out = {1'b1, {13{1'b0}}};
      else fit_out = {1'b0, {13{1'b1}}};
    end
  endfunction
  wire signed [41:0] x0_w = n0 <<< 4;
  wire signed [25:0] x0 = fit_in(x0_w);
  wire signed [41:0] x1_w = n1 <<< 4;
  wire signed [25:0] x1 = fit_in(x1_w);
  wire signed [41:0] x2_w = n2 <<< 4;
  wire signed [25:0] x2 = fit_in(x2_w);
  wire signed [41:0] x3_w = n3 <<< 4;
  wire signed [25:0] x3 = fit_in(x3_w);
  wire signed [25:0] a_c, b_c, c_c, d_c;
  coef_logic coef_ (.n0(x0), .n1(x1), .n2(x2), .n3(x3), .a(a_c), .b(b_c), .c(c_c), .d(d_c));
  // The coefficient register: full until the evaluator takes it.
  reg signed [25:0] ca, cb, cc, cd;
  reg [3:0] ck;
  reg cclose, cvalid;
  wire e_ready, e_valid;
  wire signed [25:0] e_out;
  assign in_ready = !cvalid || e_ready;
  always @(posedge clk) begin
    if (rst) cvalid <= 1'b0;
    else if (in_valid && in_ready) begin
      ca <= a_c; cb <= b_c; cc <= c_c; cd <= d_c; ck <= k; cclose <= closes; cvalid <= 1'b1;
    end else if (e_ready) cvalid <= 1'b0;
  end
  horner_unit eval_ (.clk(clk), .rst(rst), .in_valid(cvalid), .in_ready(e_ready),
    .a(ca), .b(cb), .c(cc), .d(cd), .k(ck), .closes(cclose), .out_valid(e_valid), .rg(e_out));
  assign out_valid = e_valid;
  wire signed [53:0] pixel_c_r = e_out + 54'sd8;
  wire signed [53:0] pixel_c_w = pixel_c_r >>> 4;
  wire signed [13:0] pixel_c = fit_out(pixel_c_w);
  assign pixel = pixel_c;
endmodule
